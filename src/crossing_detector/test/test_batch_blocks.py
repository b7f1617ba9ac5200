"""The batch path over bags whose ABA blocks have chunks of their own (`aba_acquisition.bag.block_index`):
the passages of the older layout, chunks decompressed only for windows, a damaged chunk flagged."""
import dataclasses
import warnings

import numpy as np
import pytest
from mcap.reader import make_reader

from aba_acquisition.bag import CorruptBagWarning, TruncatedBagWarning, bag_info
from aba_acquisition.bag.block_index import BLOCK_INDEX_NAME, DeferredChunk, parse_index
from crossing_detector.batch import iter_bag_passages, localize_bag
from crossing_detector.localizer import LocalizerConfig
from crossing_detector.localizer_sim import SimConfig, SimCrossing, SimulatedRun
from crossing_detector.register import Register
from sim_bag import write_old_layout, write_run_bag

ROUTE = SimConfig(segments=((900.0, 0.0),), speed_mps=15.0, accel_mps2=1.5, out_and_back=False,
                  crossings=(SimCrossing(250.0, True, 'right'), SimCrossing(600.0, False, 'left')),
                  start_s_m=20.0, end_s_m=820.0, seed=7)


@pytest.fixture(scope='module')
def bags(tmp_path_factory):
    tmp = tmp_path_factory.mktemp('blocks')
    sc = SimulatedRun(ROUTE)
    new = write_run_bag(sc, tmp / 'new.mcap', 'zstd')
    return sc, new, write_old_layout(new, tmp / 'old.mcap')


def aba_chunks(path):
    with open(path, 'rb') as f:
        return sorted((i.chunk_offset, i) for i in (parse_index(m.metadata) for m in make_reader(f).iter_metadata()
                                                    if m.name == BLOCK_INDEX_NAME))


def same(a, b) -> bool:
    for name, u in vars(a).items():
        v = getattr(b, name)
        if isinstance(u, np.ndarray):
            if not np.array_equal(u, v):
                return False
        elif isinstance(u, float):
            if not (u == v or (np.isnan(u) and np.isnan(v))):
                return False
        elif u != v:
            return False
    return True


def test_both_layouts_give_the_same_passages_and_only_window_chunks_are_decompressed(bags):
    sc, new, old = bags
    assert aba_chunks(old) == [] and len(aba_chunks(new)) > 40
    register = Register(sc.crossings)
    DeferredChunk.decompressions = 0
    from_old = localize_bag(old, register, LocalizerConfig(run_id='r'))
    assert DeferredChunk.decompressions == 0                      # an old bag: its blocks' bytes, as before
    from_new = localize_bag(new, register, LocalizerConfig(run_id='r'))
    assert len(from_new) == len(from_old) == 4 and all(same(a, b) for a, b in zip(from_old, from_new))
    touched = DeferredChunk.decompressions
    assert 0 < touched < len(aba_chunks(new)) / 2                 # the windows' chunks, not the run's
    far = Register(list(sc.crossings)[:1])                        # one crossing: fewer chunks
    DeferredChunk.decompressions = 0
    assert len(localize_bag(new, far)) == 2
    assert 0 < DeferredChunk.decompressions < touched


def test_no_chunk_is_decompressed_when_no_window_needs_one(bags):
    sc, new, _ = bags
    elsewhere = Register([dataclasses.replace(c, lat_deg=c.lat_deg + 0.05) for c in sc.crossings])  # 5.5 km off
    DeferredChunk.decompressions = 0
    assert localize_bag(new, elsewhere) == []
    assert DeferredChunk.decompressions == 0


def test_a_damaged_aba_chunk_flags_the_windows_it_cuts_into_and_is_counted(bags, tmp_path):
    sc, new, _ = bags
    register = Register(sc.crossings)
    clean = localize_bag(new, register)
    p = clean[0]
    impact = p.first_sample_index + p.impact_index
    offset, index = next((o, i) for o, i in aba_chunks(new) if any(
        h.first_sample_index <= impact < h.first_sample_index + h.samples_per_channel for h in i.headers))
    lo = min(h.first_sample_index for h in index.headers)
    hi = max(h.first_sample_index + h.samples_per_channel for h in index.headers)
    data = bytearray(new.read_bytes())
    data[offset + 9 + 100] ^= 0x5A                   # inside the compressed blocks
    bad = tmp_path / 'bad.mcap'
    bad.write_bytes(bytes(data))
    damage = []
    with pytest.warns(CorruptBagWarning):
        got = list(iter_bag_passages(bad, register, damage=damage))
    assert damage[0].chunks == 1 and damage[0].messages == len(index.headers)
    assert len(got) == len(clean)
    hit = 0
    for a, b in zip(clean, got):
        assert (a.crossing_id, a.channel_name, a.wheel) == (b.crossing_id, b.channel_name, b.wheel)
        if a.first_sample_index < hi and lo < a.first_sample_index + a.aba.size:   # its window cuts into the chunk
            hit += 1
            assert 'missing_samples' in b.flags
        else:       # (the gap moves the other passages' fused positions by a few mm: not compared exactly)
            assert 'missing_samples' not in b.flags and b.flags == a.flags
    assert hit >= 1


def test_a_damaged_aba_chunk_no_window_needs_changes_nothing_and_verify_finds_it(bags, tmp_path):
    """The batch path checks an ABA chunk's CRC only when a window opens it: a damaged chunk away
    from every crossing is not read, so the passages are bit-identical and the run reports no damage;
    `bag_info(verify=True)` (`bag info --verify`) reads every chunk and reports it."""
    sc, new, _ = bags
    register = Register(sc.crossings)
    clean = localize_bag(new, register, LocalizerConfig(run_id='r'))
    windows = [(min(h.first_sample_index for h in i.headers), max(h.first_sample_index + h.samples_per_channel
                                                                   for h in i.headers)) for _, i in aba_chunks(new)]
    far = [k for k, (lo, hi) in enumerate(windows)
           if all(hi + 50_000 < p.first_sample_index or p.first_sample_index + p.aba.size + 50_000 < lo for p in clean)]
    offset, _ = aba_chunks(new)[far[len(far) // 2]]
    data = bytearray(new.read_bytes())
    data[offset + 9 + 100] ^= 0x5A
    bad = tmp_path / 'bad_far.mcap'
    bad.write_bytes(bytes(data))
    damage = []
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        got = list(iter_bag_passages(bad, register, LocalizerConfig(run_id='r'), damage=damage))
    assert damage == [] and len(got) == len(clean) and all(same(a, b) for a, b in zip(clean, got))
    verified = bag_info(bad, verify=True)
    assert len(verified.damage) == 1 and verified.damage[0].offsets == [offset]



def test_a_bag_cut_anywhere_reports_no_healthy_passage_it_could_not_read_whole(bags, tmp_path):
    """The new-layout bag cut at 8 places across the file (the last inside the summary): every
    passage found is either one of the intact bag's, unchanged, or flagged (e.g. `truncated`);
    never one that looks healthy with samples it did not have; the cut warned and reported."""
    sc, new, _ = bags
    register = Register(sc.crossings)
    clean = localize_bag(new, register)
    data = new.read_bytes()
    cut = tmp_path / 'cut.mcap'
    for at in np.linspace(len(data) * 0.2, len(data) - 200, 8).astype(int).tolist():
        cut.write_bytes(data[:at])
        damage = []
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter('always')
            got = list(iter_bag_passages(cut, register, damage=damage))
        if not damage:      # cut inside the summary: the data section is whole, nothing lost or warned
            assert not caught and len(got) == len(clean) and all(map(same, clean, got)), at
        assert bool(damage) == any(issubclass(w.category, TruncatedBagWarning) for w in caught), at
        for b in got:
            assert b.flags or any(same(a, b) for a in clean), (at, b.crossing_id, b.channel_name)


def test_a_chunk_whose_blocks_are_not_its_index_ones_flags_the_windows_and_stops_nothing(bags, tmp_path, monkeypatch):
    """A writer bug that indexes every block with a sequence its message does not carry: the chunk
    passes its CRC, so the lie is found only when a window first needs the chunk. The run goes on:
    the chunk warns once, its blocks' samples count as missing, and every window that needed them is
    flagged `missing_samples` (never assessed healthy); nothing is raised."""
    from aba_acquisition.bag import writer as writer_module
    from aba_acquisition.bag.block_index import block_header
    sc, new, _ = bags

    def lying(cdr, log_time_ns):
        h = block_header(cdr, log_time_ns)
        return h._replace(sequence=h.sequence + 1)

    monkeypatch.setattr(writer_module, 'block_header', lying)
    bad = write_run_bag(sc, tmp_path / 'lying.mcap', 'zstd')
    monkeypatch.undo()
    register = Register(sc.crossings)
    clean = localize_bag(new, register, LocalizerConfig(run_id='r'))
    with pytest.warns(CorruptBagWarning, match='count as missing samples'):
        got = localize_bag(bad, register, LocalizerConfig(run_id='r'))
    assert len(got) == len(clean) == 4
    for a, b in zip(clean, got):
        assert (a.crossing_id, a.channel_name, a.wheel) == (b.crossing_id, b.channel_name, b.wheel)
        assert 'missing_samples' in b.flags and 'missing_samples' not in a.flags
