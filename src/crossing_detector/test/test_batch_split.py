"""The batch path over a run the recorder split into several files (`split_size_mb`,
`split_duration_s`): the same passages as from one file, and a file missing from the middle costs
only the passages whose windows it held, each flagged, with a warning naming the file (the passages
after the gap are still found whole; their filter has lost the gap's GPS and tacho, so they may
differ in the last digits)."""
import math
import warnings
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader

from crossing_detector.batch import localize_bag
from crossing_detector.localizer import LocalizerConfig
from crossing_detector.localizer_sim import SimConfig, SimCrossing, SimulatedRun
from crossing_detector.register import Register
from sim_bag import write_run_bag

ROUTE = SimConfig(segments=((1300.0, 0.0),), speed_mps=16.0, accel_mps2=1.5, out_and_back=False,
                  crossings=(SimCrossing(250.0, True, 'right'), SimCrossing(620.0, False, 'left'),
                             SimCrossing(1000.0, True, 'left')),
                  start_s_m=20.0, end_s_m=1220.0, seed=11)
CONFIG = LocalizerConfig(run_id='split')


@pytest.fixture(scope='module')
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('split')
    sc = SimulatedRun(ROUTE)
    one = write_run_bag(sc, tmp / 'one.mcap')
    by_size = write_run_bag(sc, tmp / 'by_size', split_size_bytes=2_000_000)
    by_time = write_run_bag(sc, tmp / 'by_time', split_duration_s=7.0)
    return Register(sc.crossings), one, by_size, by_time


def files_of(folder: Path) -> list[Path]:
    return sorted(folder.glob('*.mcap'), key=lambda f: int(f.stem.rsplit('_', 1)[1]))


def same(a, b) -> bool:
    return all(np.array_equal(u, getattr(b, k)) if isinstance(u, np.ndarray)
               else (u == getattr(b, k) or (isinstance(u, float) and math.isnan(u) and math.isnan(getattr(b, k))))
               for k, u in vars(a).items())


def window_ns(p) -> tuple[int, int]:
    before_s = p.impact_index / p.sample_rate_hz
    return int(p.stamp_ns - before_s * 1e9), int(p.stamp_ns + (len(p.aba) / p.sample_rate_hz - before_s) * 1e9)


def test_a_split_run_gives_the_passages_of_one_file(runs):
    register, one, by_size, by_time = runs
    whole = localize_bag(one, register, CONFIG)
    assert len(whole) == 6 and all(p.complete and not p.flags for p in whole)
    for folder in (by_size, by_time):
        assert len(files_of(folder)) >= 4
        split = localize_bag(folder, register, CONFIG)
        assert len(split) == len(whole) and all(same(a, b) for a, b in zip(whole, split))


def test_a_file_missing_from_a_split_run_flags_only_the_passages_it_held(runs):
    register, one, by_size, _ = runs
    whole = localize_bag(one, register, CONFIG)
    files = files_of(by_size)
    held = None
    for f in files[1:-1]:                    # the middle file that holds a whole passage window
        with open(f, 'rb') as stream:
            stats = make_reader(stream).get_summary().statistics
        lo, hi = stats.message_start_time, stats.message_end_time
        inside = [i for i, p in enumerate(whole) if lo <= window_ns(p)[0] and window_ns(p)[1] <= hi]
        if inside:
            held = f, lo, hi, inside
            break
    assert held is not None
    gone, lo, hi, inside = held
    gone.unlink()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter('always')
        got = localize_bag(by_size, register, CONFIG)
    assert any(gone.name in str(w.message) for w in caught)
    by_key = {(p.crossing_id, p.axle, p.side): p for p in got}
    far = 2_000_000_000                     # 2 s away from the gap: nothing of it is needed there
    checked = 0
    for i, p in enumerate(whole):
        q = by_key.get((p.crossing_id, p.axle, p.side))
        if i in inside:
            assert q is None or ('missing_samples' in q.flags and not q.complete)
        elif window_ns(p)[1] < lo - far or window_ns(p)[0] > hi + far:
            assert q is not None and q.complete and not q.flags and abs(q.stamp_ns - p.stamp_ns) < 1_000_000
            checked += 1
    assert checked >= 2
