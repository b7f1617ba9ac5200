"""`AbaRing.span_where` (the samples a passage window can take) against the brute-force scan of
every buffered sample, for odometer histories with a reversal, stand-still, extrapolation after the
latest reading and ABA gaps."""
import numpy as np
import pytest

from aba_acquisition.channels import Block, ChannelInfo
from crossing_detector.odometer_history import OdometerHistory
from crossing_detector.window import AbaRing

CH = (ChannelInfo(name='a1_left_z', axle=1, side='left', axis='vertical', offset_from_gps_m=1.0),)
FS = 2560.0


def ring_and_history(seed: int):
    rng = np.random.default_rng(seed)
    ring = AbaRing(30.0)
    t0, first = 1_000_000_000, 0
    for i in range(16):
        n = 2560                                          # 1 s blocks: a reversal inside a block
        if i in (5, 11):
            first += 300                                  # a gap in the sample index
        jitter = int(rng.integers(-20_000, 20_000))       # stamp jitter of the block [ns]
        ring.push(Block(sequence=i, first_sample_index=first, sample_rate_hz=FS,
                        stamp_ns=t0 + int(first * 1e9 / FS) + jitter, channels=CH,
                        data=np.zeros((1, n), np.float32)))
        first += n
    h = OdometerHistory(4096)
    end_ns = t0 + int(first * 1e9 / FS)
    stamps = np.sort(rng.integers(t0 - 200_000_000, end_ns - 300_000_000, 400))
    # forward, back (sharp reversals), stand-still, forward again
    speed = np.select([stamps < t0 + 3.3e9, stamps < t0 + 6.7e9, stamps < t0 + 8.2e9], [12.0, -8.0, 0.0], 10.0)
    d = np.concatenate([[0.0], np.cumsum(speed[1:] * np.diff(stamps) * 1e-9)])
    for t, v in zip(stamps, d):
        h.append(int(t), float(v))
    h.speed_mps = 9.0
    return ring, h


@pytest.mark.parametrize('seed', range(6))
def test_span_holds_every_sample_in_the_interval(seed):
    ring, h = ring_and_history(seed)
    x_of = lambda s: 3.0 + 1.01 * (h.distance_at(s) - 20.0)   # noqa: E731
    index = np.arange(ring.start_index, ring.end_index, dtype=np.int64)
    x = x_of(ring.stamp_of(index))
    rng = np.random.default_rng(100 + seed)
    turns = np.flatnonzero(np.diff(np.sign(np.diff(x))) != 0) + 1     # where the coach turned
    assert turns.size >= 2
    intervals = [(float(x[i]) - 0.05, float(x[i]) + 0.05) for i in turns]   # just around a turning point
    intervals += [(lo, lo + float(rng.uniform(0.0, 6.0))) for lo in rng.uniform(x.min() - 2, x.max(), 40)]
    for lo, hi in intervals:
        i0, i1 = ring.span_where(x_of, lo, hi, h.arrays()[0])
        hit = index[(x >= lo) & (x <= hi)]
        if hit.size:
            assert i0 <= hit[0] and hit[-1] < i1, (lo, hi, i0, i1, hit[0], hit[-1])
        assert ring.start_index <= i0 <= i1 <= ring.end_index


@pytest.mark.parametrize('seed', range(3))
def test_cut_equals_the_samples_of_every_block_it_overlaps(seed):
    """`AbaRing.cut` (which visits only the blocks around the range) against a brute-force lookup
    of every sample index in every buffered block: values, missing count (gaps, evicted, beyond
    the end) and clipping, for ranges anywhere in and around the ring."""
    rng = np.random.default_rng(seed)
    ring, first = AbaRing(3.0), 0
    for i in range(12):
        n = int(rng.integers(200, 900))
        if i in (3, 8):
            first += int(rng.integers(1, 500))            # gaps in the sample index
        ring.push(Block(sequence=i, first_sample_index=first, sample_rate_hz=FS, stamp_ns=int(first * 1e9 / FS),
                        channels=CH, data=rng.normal(size=(1, n)).astype(np.float32),
                        clipped=np.array([i == 9])))
        first += n
    held = {b.first_sample_index + k: (float(b.data[0, k]), bool(b.clipped[0]))
            for b in ring._blocks for k in range(b.n_samples)}
    for _ in range(60):
        a = int(rng.integers(ring.start_index - 300, ring.end_index + 300))
        b = a + int(rng.integers(0, 2000))
        cut = ring.cut(CH[0].name, a, b)
        want = [held.get(i, (0.0, False)) for i in range(a, b)]
        assert cut.data.tolist() == [v for v, _ in want]
        assert cut.missing == sum(i not in held for i in range(a, b))
        assert cut.clipped == any(c for _, c in want)


def test_the_block_index_follows_every_change_of_the_ring():
    """The ring caches its blocks' first sample indices and stamps between changes: queried after
    every push (with eviction), stand-still drop and source restart, `stamps`, `stamp_of` and a
    cut of the newest block equal what the blocks held then give."""
    rng = np.random.default_rng(3)
    ring, first, t0 = AbaRing(1.5), 0, 1_000_000_000
    for i in range(40):
        if i == 25:
            first = 0                                     # the source restarted: the ring starts over
        n = int(rng.integers(200, 900))
        data = rng.normal(size=(1, n)).astype(np.float32)
        ring.push(Block(sequence=i, first_sample_index=first, sample_rate_hz=FS,
                        stamp_ns=t0 + int(first * 1e9 / FS), channels=CH, data=data))
        first += n
        if i % 9 == 8 and len(ring) >= 4:                 # a stand-still: the middle blocks dropped
            _, t = ring.stamps()
            assert ring.drop_between(int(t[0]), int(t[-1])) > 0
        blocks = list(ring._blocks)
        idx, t = ring.stamps()
        assert idx.tolist() == [b.first_sample_index for b in blocks]
        assert t.tolist() == [b.stamp_ns for b in blocks]
        k = int(rng.integers(0, len(blocks)))
        assert int(ring.stamp_of(np.array([blocks[k].first_sample_index]))[0]) == blocks[k].stamp_ns
        newest = blocks[-1]
        cut = ring.cut(CH[0].name, newest.first_sample_index, newest.end_sample_index)
        assert cut.missing == 0 and cut.data.tolist() == data[0].tolist()


def test_the_compiled_grid_is_the_numpy_grid():
    """`window._span_grid` (compiled) against the grid written with NumPy: block edges and the
    samples -1..+2 around every knot inside the ring, in its block and the one before, sorted and
    unique; blocks of 1 to 3,000 samples with gaps and stamp jitter, knots before, inside and after
    the ring and on its first and last samples' stamps, stamps near 2^60 ns."""
    from crossing_detector.window import _span_grid
    rng = np.random.default_rng(11)
    for _ in range(200):
        fs = float(rng.choice([2560.0, 25600.0, 333.3]))
        nb = int(rng.integers(1, 80))
        sizes = rng.integers(1, 3000, nb)
        first = np.cumsum(np.concatenate(([0], sizes[:-1] + rng.integers(0, 3, nb - 1) * rng.integers(0, 500, nb - 1))))
        t0 = int(rng.choice([0, 1_000_000_000, 1 << 60]))
        t = np.maximum.accumulate(t0 + (first * 1e9 / fs).astype(np.int64) + rng.integers(-50_000_000, 50_000_000, nb))
        end_index = int(first[-1] + sizes[-1])
        knots = np.sort(rng.integers(t[0] - 10**9, t[-1] + 3 * 10**9, int(rng.integers(0, 900))))
        end_ns = int(t[-1] + (end_index - first[-1]) * 1e9 / fs)       # just after the last sample
        knots = np.sort(np.concatenate((knots, [t[0], t[0] - 1, end_ns - 1, end_ns, end_ns + 1],
                                        rng.choice(t, 3), end_ns - rng.integers(0, int(2e9 / fs), 3))))
        first.flags.writeable = t.flags.writeable = False
        last = np.append(first[1:] - 1, end_index - 1)
        k = knots[(knots >= t[0]) & (knots <= t[-1] + (last[-1] - first[-1] + 1) * 1e9 / fs)]
        seg = np.searchsorted(t, k, side='right') - 1
        parts = [first, last]
        for s in (seg, np.maximum(seg - 1, 0)):
            near = first[s] + np.floor((k - t[s]) * fs / 1e9).astype(np.int64)
            parts += [np.clip(near + d, first[s], last[s]) for d in (-1, 0, 1, 2)]
        np.testing.assert_array_equal(_span_grid(first, t, end_index, knots, fs), np.unique(np.concatenate(parts)))
