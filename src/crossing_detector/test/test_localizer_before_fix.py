"""Crossings passed before the first GPS fix (issue 16: a run that starts in a tunnel) are placed
back along the odometer once the filter initialises and reported `passed_before_fix` +
`position_uncertain`: without a window when their ABA is gone, with one (impact found) when it
is still in the ring; never assessed, never "healthy"."""
import dataclasses

import pytest

from crossing_detector.assess import DEFAULT_CONFIG
from crossing_detector.crossing_verdict import verdicts_of
from crossing_detector.evaluation import evaluate
from crossing_detector.health_records import health_record
from crossing_detector.localizer import Localizer, LocalizerConfig
from crossing_detector.localizer_sim import SimConfig, SimCrossing, SimulatedRun, feed
from crossing_detector.register import Register

from test_localizer import origin_error_m

#  X01-X03 passed in the first 40 s without GPS (X01-X02: ABA out of the 10 s ring; X03 7 s before
#  the filter initialises: ABA still buffered), X04 just after the first fix (sigma still large),
#  X05-X06 later
CROSSINGS = (SimCrossing(150.0, True, 'left'), SimCrossing(300.0, False, 'right'), SimCrossing(450.0, True, 'right'),
             SimCrossing(560.0, False, 'left'), SimCrossing(900.0, True, 'left'), SimCrossing(1200.0, False, 'left'))


def _run(segments, seed: int):
    cfg = SimConfig(segments=segments, crossings=CROSSINGS, speed_mps=15.0, accel_mps2=1.5, out_and_back=False,
                    start_s_m=20.0, end_s_m=1400.0, outage=(0.0, 40.0), seed=seed)
    sc = SimulatedRun(cfg)
    # a crossing on a parallel line 300 m to the side of X02, never passed
    side = dataclasses.replace(sc.crossings[1], id='SIDE', lat_deg=sc.crossings[1].lat_deg + 300.0 / 111_000.0)
    loc = Localizer(Register(tuple(sc.crossings) + (side,)), LocalizerConfig(run_id='tunnel'))
    return sc, loc, feed(loc, sc.events())


@pytest.fixture(scope='module', params=[((2000.0, 0.0),), ((700.0, 1 / 1000.0), (1300.0, 0.0)),
                                        ((700.0, 1 / 300.0), (1300.0, 0.0))],
                ids=['straight', 'R1000_curve', 'R300_curve'])   # R 300 m: 134 deg before the first fix
def tunnel_start(request):
    return _run(request.param, seed=7 + int(request.param[0][1] * 1000))


def test_every_crossing_passed_before_the_first_fix_is_reported_flagged(tunnel_start):
    sc, loc, passages = tunnel_start
    got = sorted((p.crossing_id, p.direction, p.channel_name) for p in passages)
    assert got == sorted((t.crossing_id, t.direction, t.channel_name) for t in sc.truth)   # none lost, none invented
    before = {p.crossing_id for p in passages if 'passed_before_fix' in p.flags}
    assert before == {'X01', 'X02', 'X03'}
    assert loc.status()['passed_before_fix'] == 3
    truth_ns = {(t.crossing_id, t.channel_name): t.stamp_ns for t in sc.truth}
    for p in passages:
        if p.crossing_id in before:
            assert not p.complete and 'position_uncertain' in p.flags
            # when it was passed, from the odometer (within the along-track uncertainty)
            assert abs(p.stamp_ns - truth_ns[(p.crossing_id, p.channel_name)]) * 1e-9 < 1.0
        elif p.crossing_id != 'X04':
            assert p.complete, (p.crossing_id, p.flags)
    for p in passages:
        if p.crossing_id in ('X01', 'X02'):            # ABA long gone: no window
            assert p.aba.size == 0 and 'truncated' in p.flags
        if p.crossing_id in ('X03', 'X04'):            # ABA still buffered: cut and aligned
            assert p.aba.size > 0 and 'impact_not_found' not in p.flags and 'truncated' not in p.flags
            assert abs(origin_error_m(sc, p)) < 0.05


def test_a_crossing_passed_before_the_fix_is_never_assessed(tunnel_start):
    sc, loc, passages = tunnel_start
    evaluated = [(p, evaluate(p, None, DEFAULT_CONFIG)) for p in passages]
    for p, ev in evaluated:
        if 'passed_before_fix' in p.flags:
            assert not ev.assessed and ev.message.startswith('incomplete: ') and 'passed_before_fix' in ev.message
            row = health_record(p, ev, DEFAULT_CONFIG, 'test')
            assert not row.assessed and not row.complete and row.type1_detected is None
            assert 'passed_before_fix' in row.flags
    verdicts = {v.crossing_id: v for v in verdicts_of(evaluated, None, DEFAULT_CONFIG, 1.0)}
    for cid in ('X01', 'X02', 'X03'):
        assert verdicts[cid].verdict == 'not_assessed'


def test_with_gps_from_the_start_nothing_is_placed_back():
    sc = SimulatedRun(SimConfig(segments=((2000.0, 0.0),), crossings=CROSSINGS, speed_mps=15.0, accel_mps2=1.5,
                                out_and_back=False, start_s_m=20.0, end_s_m=1400.0, seed=9))
    loc = Localizer(Register(tuple(sc.crossings)), LocalizerConfig())
    passages = feed(loc, sc.events())
    assert loc.status()['passed_before_fix'] == 0
    assert all(p.complete for p in passages) and len(passages) == len(sc.truth)
