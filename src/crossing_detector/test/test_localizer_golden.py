"""The localizer's passages on a fixed simulated run equal the ones recorded before the issue-19
speed work (git d6b2d70, `benchmarks/bench_batch.py` checks the same against that
revision on recorded bags). Integers, strings and flags must be equal; floats and the ABA/distance
arrays agree to 1e-6 (relative 1e-6 for the ABA): the file was written on another machine, and
BLAS kernels may round the last bit of a 7x7 product differently on another CPU.

    python test_localizer_golden.py --write      # re-record (only for an intended behaviour change)
"""
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np

from crossing_detector.batch import localize_bag
from crossing_detector.localizer import Localizer, LocalizerConfig
from crossing_detector.localizer_sim import T0_NS, SimulatedRun, feed, two_way_route
from crossing_detector.register import Register
from sim_bag import write_run_bag

GOLDEN = Path(__file__).parent / 'data' / 'golden_passages.json'
# out and back (a reversal), curves of R 1500/2000 m, a 25 s GPS outage, a 30 m GPS jump, and the
# ABA block right after the first impact lost
_BASE = two_way_route(n_crossings=4, spacing_m=260.0, seed=8, outage=(30.0, 25.0), jumps=((75.0, 30.0, 6),))
ROUTE = dataclasses.replace(_BASE, gaps=(int((SimulatedRun(_BASE).truth[0].stamp_ns - T0_NS) * 1e-9 * _BASE.fs_hz
                                             // _BASE.block_samples) + 1,))


def fingerprint(passages) -> list[dict]:
    out = []
    for p in passages:
        d = {k: v for k, v in dataclasses.asdict(p).items() if k not in ('aba', 'distance_m')}
        d['aba'] = [float(p.aba.sum(dtype=np.float64)), float(np.abs(p.aba).max(initial=0.0)), int(p.aba.size)]
        d['distance_m'] = [float(p.distance_m[0]), float(p.distance_m[-1])] if p.distance_m.size else []
        out.append(d)
    return out


def run() -> list[dict]:
    sc = SimulatedRun(ROUTE)
    return fingerprint(feed(Localizer(Register(sc.crossings), LocalizerConfig(run_id='golden')), sc.events()))


def close(a, b) -> bool:
    if isinstance(a, float) or isinstance(b, float):
        return bool(np.isclose(a, b, rtol=1e-6, atol=1e-6, equal_nan=True))
    if isinstance(a, list):
        return len(a) == len(b) and all(close(u, v) for u, v in zip(a, b))
    return a == b


def test_passages_equal_the_recorded_ones():
    want = json.loads(GOLDEN.read_text())
    got = run()
    assert len(got) == len(want) == 16
    assert any(not p['complete'] for p in want) and {p['direction'] for p in want} == {'facing', 'trailing'}
    for g, w in zip(got, want):
        bad = {k: (g[k], w[k]) for k in w if not close(g[k], w[k])}
        assert not bad, (w['crossing_id'], w['channel_name'], w['direction'], bad)


def test_the_batch_path_gives_the_recorded_passages(tmp_path):
    """The same run written to a bag and read back by `batch.localize_bag`."""
    sc = SimulatedRun(ROUTE)
    bag = write_run_bag(sc, tmp_path / 'golden.mcap')
    got = fingerprint(localize_bag(bag, Register(sc.crossings), LocalizerConfig(run_id='golden')))
    want = json.loads(GOLDEN.read_text())
    assert len(got) == len(want)
    for g, w in zip(got, want):
        bad = {k: (g[k], w[k]) for k in w if not close(g[k], w[k])}
        assert not bad, (w['crossing_id'], w['channel_name'], w['direction'], bad)


if __name__ == '__main__' and '--write' in sys.argv:
    GOLDEN.parent.mkdir(exist_ok=True)
    GOLDEN.write_text(json.dumps(run(), indent=1) + '\n')
    print(f'wrote {GOLDEN}')
