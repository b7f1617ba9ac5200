"""Stand-stills inside a crossing window (issue 16): the ring drops what the stand-still recorded
(keeping a stretch at either end), so a wheel standing before, on or just past a nose, for a few
seconds or far longer than the ring, still has its impact found."""
import numpy as np
import pytest

from aba_acquisition.channels import Block, ChannelInfo
from crossing_detector.localizer import Localizer, LocalizerConfig
from crossing_detector.localizer_sim import T0_NS, SimConfig, SimCrossing, SimulatedRun, feed
from crossing_detector.register import Register
from crossing_detector.window import AbaRing

from test_localizer import origin_error_m

NOSE_M = 400.0
FRONT_M = 10.75                     # axle 1 ahead of the antenna (SimConfig.channel_offsets_m)


def _block(i: int, n: int = 100, fs: float = 1000.0) -> Block:
    ch = (ChannelInfo(name='z', axle=1, side='left', axis='vertical', offset_from_gps_m=0.0),)
    return Block(sequence=i, stamp_ns=int(i * n * 1e9 / fs), first_sample_index=i * n, sample_rate_hz=fs, channels=ch,
                 data=np.full((1, n), float(i), np.float32), clipped=np.zeros(1, bool))


def test_ring_drops_a_stand_still_and_joins_the_cut():
    ring = AbaRing(1.0)                                   # 10 blocks of 0.1 s
    for i in range(8):
        ring.push(_block(i))
    assert ring.drop_between(int(0.25e9), int(0.65e9)) == 300    # blocks 3, 4, 5 lie inside
    assert ring.drop_between(int(0.25e9), int(0.65e9)) == 0
    assert ring.cuts_in(0, 800) == 300 and ring.cuts_in(0, 300) == 0
    cut = ring.cut('z', 250, 650)                         # joined across the cut, nothing missing
    assert cut.missing == 0 and cut.data.size == 100
    assert np.array_equal(np.unique(cut.data), [2.0, 6.0])
    assert ring.held(np.array([299, 300, 599, 600])).tolist() == [True, False, False, True]
    for i in range(8, 13):                                # dropped samples do not use up the ring
        ring.push(_block(i))
    assert ring.start_index == 0
    ring.push(_block(13))
    assert ring.start_index == 100
    assert ring.drop_between(0, int(2e9)) == 900          # never the newest block
    assert len(ring) == 1


def _run(front_past_nose_m: float, dwell_s: float, seed: int):
    cfg = SimConfig(segments=((800.0, 0.0),), crossings=(SimCrossing(NOSE_M, True, 'left'),),
                    speed_mps=8.0, accel_mps2=0.5, out_and_back=False, start_s_m=20.0, end_s_m=700.0,
                    stops=((NOSE_M + front_past_nose_m - FRONT_M, dwell_s),), seed=seed)
    sc = SimulatedRun(cfg)
    loc = Localizer(Register(tuple(sc.crossings)), LocalizerConfig())
    return sc, loc, feed(loc, sc.events())


@pytest.mark.parametrize('front_past_nose_m, dwell_s, seed', [
    (-0.4, 5.0, 1),      # front wheel stops before the nose tip: its impact comes after the departure
    (0.1, 120.0, 2),     # on the nose, before the landing point (0.25 m), for 12 ring lengths
    (0.6, 120.0, 3),     # just past the landing point: the impact was in the braking
    (1.5, 30.0, 4),      # between the axles: the rear wheel stands 1 m before the nose
])
def test_a_wheel_standing_in_a_window_still_has_its_impact(front_past_nose_m, dwell_s, seed):
    sc, loc, passages = _run(front_past_nose_m, dwell_s, seed)
    got = {p.channel_name: p for p in passages}
    assert sorted(got) == sorted(t.channel_name for t in sc.truth) and len(passages) == 2
    for p in passages:
        assert p.complete, p.flags
        assert abs(origin_error_m(sc, p)) < 0.05
        assert p.distance_m[p.impact_index] == pytest.approx(0.25, abs=1e-3)
        assert 0.3 < p.speed_mps < 8.5                   # the speed at the impact, not over the stop
    if dwell_s > 2 * loc.config.standstill_keep_s + 1.0:
        assert loc.ring.dropped_samples > 0.9 * (dwell_s - 2.0) * 25600
        # the wheel standing in its window: the stop is cut out of it, marked, and the window
        # holds at most the kept stretches of it
        standing = got['a1_left_z'] if -1.0 < front_past_nose_m < 2.0 else got['a2_left_z']
        assert 'standstill_cut' in standing.flags
        assert standing.aba.size < 8.0 * 25600         # braking + kept stretches + departure, not 30-120 s


def test_a_reversal_right_after_a_crossing_fires_it_and_keeps_the_two_passes_apart():
    """The coach turns back with its rear wheel 2.3 m past a nose (before the trigger line): the
    outward passage fires at the reversal, and neither pass's window takes the other's samples."""
    from test_localizer import scenario
    nose = 520.0                                  # X02 of test_localizer.ROUTE
    sc = scenario(end_s_m=nose + 2.3 - 8.25, stop_s=20.0)
    loc = Localizer(Register(tuple(sc.crossings)), LocalizerConfig())
    passages = feed(loc, sc.events())
    got = sorted((p.crossing_id, p.direction, p.channel_name) for p in passages)
    assert got == sorted((t.crossing_id, t.direction, t.channel_name) for t in sc.truth) and len(got) == 8
    turn_ns = T0_NS + int(sc.turn_s * 1e9)
    for p in passages:
        assert p.complete, (p.crossing_id, p.direction, p.flags)
        assert abs(origin_error_m(sc, p)) < 0.05
        assert np.all(np.diff(p.distance_m) > 0)              # one pass: never the way back
    out = [p for p in passages if p.crossing_id == 'X02' and p.direction == 'trailing']
    back = [p for p in passages if p.crossing_id == 'X02' and p.direction == 'facing']
    assert max(p.stamp_ns for p in out) < turn_ns < min(p.stamp_ns for p in back)
