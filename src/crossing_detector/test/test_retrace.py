"""Re-tracing the track after a large position correction (issue 16, `retrace`): the crossings a
corrected track passed are found (none, one, several), a correction that passes none gives none,
a crossing already produced is not produced again, one whose trigger line is still ahead is left
to the trigger; the two-filter smoother is as good as its ends near them."""
import math

import numpy as np
import pytest

from crossing_detector.fusion import PositionFilter
from crossing_detector.fusion_kernel import NS, PSI
from crossing_detector.geodesy import LocalPlane
from crossing_detector.pass_trigger import PassageTrigger, RegisterPlane, Triggered
from crossing_detector.register import Crossing, Register
from crossing_detector.retrace import GoodState, Retracer, odometer_path, passed_crossings, smooth

PLANE = LocalPlane(52.0, 4.4)
R_M = 300.0                     # a left curve of R 300 m from s = 300 m to s = 900 m (115 deg)
CURVE = (300.0, 900.0)


def true_pose(s_m: float) -> tuple[np.ndarray, float]:
    """Antenna (east, north) and heading at arc length `s_m`: north, the curve, then straight."""
    a = min(max(s_m - CURVE[0], 0.0), CURVE[1] - CURVE[0])
    theta = a / R_M
    p = np.array([-R_M + R_M * math.cos(theta), CURVE[0] + R_M * math.sin(theta)])
    if s_m < CURVE[0]:
        p = np.array([0.0, s_m])
    rest = s_m - CURVE[1]
    if rest > 0:
        p = p + rest * np.array([-math.sin(theta), math.cos(theta)])
    return p, -theta


def register(at_s_m, side_m: float = 0.0, reverse: bool = False) -> RegisterPlane:
    """Crossings on the track at arc lengths `at_s_m` (through route along the running direction,
    or against it), optionally `side_m` to the left of it."""
    out = []
    for k, s in enumerate(at_s_m):
        p, h = true_pose(s)
        p = p + side_m * np.array([-math.cos(h), math.sin(h)])
        lat, lon = PLANE.to_latlon(float(p[0]), float(p[1]))
        out.append(Crossing(f'X{k}', 'rigid', float(lat), float(lon),
                            math.degrees(h + (math.pi if reverse else 0.0)) % 360.0, 'left'))
    return RegisterPlane(Register(tuple(out)), PLANE)


def exact_track(s0: float, s1: float, step_m: float = 1.0):
    """A re-traced track that is the true one (sigma 0.3 m, 0.5 deg), odometer = arc length."""
    path = np.arange(s0, s1 + 1e-9, step_m)
    xs = np.array([[*true_pose(s)[0], true_pose(s)[1]] for s in path])
    Ps = np.tile(np.diag([0.09, 0.09, math.radians(0.5) ** 2]), (path.size, 1, 1))
    return path, (path * 5e7).astype(np.int64), xs, Ps


def _passed(geometry, s0=200.0, s1=1000.0):
    path, stamps, xs, Ps = exact_track(s0, s1)
    return passed_crossings(geometry, path, stamps, xs, Ps, np.eye(NS), 5.0, math.radians(30.0))


def test_a_corrected_track_passing_several_crossings_finds_each_in_order_with_its_direction():
    found = _passed(register([350.0, 600.0, 880.0]))
    assert [r.trig.index for r in found] == [0, 1, 2]
    assert all(r.trig.direction == 'facing' and r.clear and r.motion_sign == 1 for r in found)
    assert [r.odometer_m for r in found] == pytest.approx([350.0, 600.0, 880.0], abs=0.05)
    back = _passed(register([600.0], reverse=True))
    assert [(r.trig.index, r.trig.direction) for r in back] == [(0, 'trailing')]


def test_a_corrected_track_passing_one_crossing_finds_only_that_one():
    # X0 behind the span, X1 in it, X2 ahead of its end
    found = _passed(register([150.0, 700.0, 1100.0]))
    assert [r.trig.index for r in found] == [1]
    assert found[0].stamp_ns == pytest.approx(700.0 * 5e7, abs=5e7 * 0.05)


def test_a_corrected_track_passing_no_crossing_finds_none():
    assert _passed(register([150.0, 1100.0])) == []             # before and after the span
    assert _passed(register([400.0, 800.0], side_m=40.0)) == []   # a parallel line 40 m to the side


def test_a_crossing_passed_only_within_the_widened_gates_is_ambiguous():
    path, stamps, xs, Ps = exact_track(200.0, 1000.0)
    Ps = Ps * (10.0 / 0.3) ** 2                              # a re-traced track of sigma 10 m
    for side_m, clear in ((0.0, True), (15.0, False)):       # on the line / a line 15 m to the side
        found = passed_crossings(register([600.0], side_m=side_m), path, stamps, xs, Ps, np.eye(NS), 5.0,
                                 math.radians(30.0))
        assert [(r.trig.index, r.clear) for r in found] == [(0, clear)]
    assert passed_crossings(register([600.0], side_m=40.0), path, stamps, xs, Ps, np.eye(NS), 5.0,
                            math.radians(30.0)) == []         # beyond 3 sigma


def test_odometer_path_spans_the_outage_without_history_and_keeps_a_reversal():
    a = GoodState(np.zeros(NS), np.eye(NS), 100.0, 0, 'tacho')
    b = GoodState(np.zeros(NS), np.eye(NS), 160.0, 6_000_000_000, 'tacho')
    d, t = odometer_path(a, b, np.zeros(0, np.int64), np.zeros(0))
    assert d[0] == 100.0 and d[-1] == 160.0 and np.all(np.diff(d) > 0) and np.diff(d).max() <= 1.0 + 1e-9
    assert np.all(np.diff(t) >= 0) and t[-1] == b.stamp_ns
    hist_t = np.arange(1, 60) * 100_000_000            # out 40 m, then back 20 m
    hist_d = 100.0 + np.concatenate([np.linspace(0.0, 40.0, 30), np.linspace(39.0, 20.0, 29)])
    back = GoodState(np.zeros(NS), np.eye(NS), 120.0, 6_000_000_000, 'tacho')
    d, _ = odometer_path(a, back, hist_t, hist_d)
    assert d.max() == pytest.approx(140.0) and d[-1] == 120.0 and np.any(np.diff(d) < 0)   # the turn kept


def _state(s_m: float, odometer_m: float, stamp_ns: int, kappa: float) -> GoodState:
    p, h = true_pose(s_m)
    x = np.zeros(NS)
    x[:3], x[3], x[4] = (*p, h), kappa, 1.0
    P = np.diag([0.25, 0.25, math.radians(0.3) ** 2, 1e-7, 1e-6, 0.5, 0.5])
    return GoodState(x, P, odometer_m, stamp_ns, 'tacho')


def test_the_smoother_is_as_good_as_its_ends_near_them_and_honest_in_between():
    a, b = _state(250.0, 250.0, 0, 0.0), _state(950.0, 950.0, 47_000_000_000, 0.0)
    path, _ = odometer_path(a, b, np.zeros(0, np.int64), np.zeros(0))
    xs, Ps = smooth(PositionFilter(), a, b, path)
    err = np.array([np.hypot(*(xs[j, :2] - true_pose(s)[0])) for j, s in enumerate(path)])
    sig = np.sqrt(Ps[:, 0, 0] + Ps[:, 1, 1])
    assert err[0] < 1.0 and err[-1] < 1.0 and err[path.size // 2] > 20.0     # DR in between is far off
    assert np.all(err <= 3.0 * sig + 1.0)                      # and its sigma says so
    assert sig[path.size // 2] > 10.0 * max(sig[0], sig[-1])
    assert abs(xs[-1, PSI] - true_pose(950.0)[1]) < 0.01


def _drive(geometry: RegisterPlane, outage_s: tuple[float, float], fired=(), speed_mps: float = 15.0):
    """A filter fed odometer (50 Hz), fixes and courses (5 Hz) along the true track, none in the
    outage; a `Retracer` watching every GPS update. Returns what it re-traced, in order."""
    f = PositionFilter()
    trigger = PassageTrigger(geometry, 5.0, 30.0, 30.0)
    retracer = Retracer(geometry, f.config, 5.0, 30.0, 30.0, 2.0)
    for stamp_ns, odometer_m, index, direction in fired:
        retracer.fired(stamp_ns, odometer_m, Triggered(index, direction))
    rng = np.random.default_rng(5)
    out = []
    for k in range(int(1150.0 / speed_mps * 50)):
        t_s = k / 50.0
        s = t_s * speed_mps
        t_ns = int(t_s * 1e9)
        f.odometer(t_ns, s, 1, speed_mps)
        if k % 10 or outage_s[0] <= t_s < outage_s[1]:
            continue
        p, h = true_pose(s)
        before = retracer.before(f)
        f.velocity(t_ns, speed_mps * math.sin(h), speed_mps * math.cos(h))
        out += retracer.after(f, before, trigger, lambda: 20.0)
        before = retracer.before(f)
        f.fix(t_ns, *(p + rng.normal(0.0, 0.5, 2)), np.eye(2) * 0.25)
        out += retracer.after(f, before, trigger, lambda: 20.0)
    return out, trigger


def test_a_tunnel_over_the_curve_re_traces_the_crossings_it_hid_once_each():
    # a 44 s tunnel from s = 240 m to 900 m over the whole curve (dead reckoning runs straight on)
    geometry = register([270.0, 500.0, 820.0, 920.0])
    found, trigger = _drive(geometry, (16.0, 60.0))
    # X3, 20 m after the exit: its trigger line still ahead when the re-trace runs (once the first
    # fix after the tunnel is confirmed by `trust_after_fixes` more, 2 s at 5 Hz)
    assert [r.trig.index for r in found] == [0, 1, 2]
    assert all(trigger.quiet_for(r.trig.index) == r.trig.direction for r in found)
    sig = [math.sqrt(r.P[0, 0] + r.P[1, 1]) for r in found]
    for r, s, sg in zip(found, (270.0, 500.0, 820.0), sig):
        assert abs(r.odometer_m - s) <= 3.0 * sg + 1.0
    assert sig[1] > sig[2]                                   # mid-tunnel less certain than near its exit
    # the same run with X1 already fired by the trigger in the tunnel: not produced again
    again, _ = _drive(geometry, (16.0, 60.0), fired=((30_000_000_000, 480.0, 1, 'facing'),))
    assert [r.trig.index for r in again] == [0, 2]


def test_no_outage_no_re_trace():
    found, _ = _drive(register([270.0, 500.0, 820.0]), (-1.0, -1.0))
    assert found == []


def test_a_tunnel_over_a_tight_curve_loses_no_passage_in_the_localizer_core():
    """20 m/s, a 32 s tunnel over a 149 deg curve of R 250 m: X02 is fired in the tunnel on the
    dead-reckoned track (flagged), X03 near the curve's end is never near that track and is only
    found by the re-trace (without it: lost), X04 right after the exit and X05 as usual."""
    from crossing_detector.localizer import Localizer, LocalizerConfig
    from crossing_detector.localizer_sim import SimConfig, SimCrossing, SimulatedRun, feed
    from test_localizer import origin_error_m
    crossings = tuple(SimCrossing(s, facing, side) for s, facing, side in (
        (250.0, True, 'left'), (600.0, False, 'right'), (840.0, True, 'right'), (1000.0, False, 'left'),
        (1250.0, True, 'left')))
    sc = SimulatedRun(SimConfig(segments=((350.0, 0.0), (650.0, 1 / 250.0), (600.0, 0.0)), crossings=crossings,
                                speed_mps=20.0, accel_mps2=1.5, out_and_back=False, start_s_m=20.0, end_s_m=1450.0,
                                outage=(20.0, 32.0), seed=3))
    loc = Localizer(Register(tuple(sc.crossings)), LocalizerConfig(run_id='tunnel-curve'))
    passages = feed(loc, sc.events())
    got = [(p.crossing_id, p.direction, p.channel_name) for p in passages]
    assert sorted(got) == sorted((t.crossing_id, t.direction, t.channel_name) for t in sc.truth)  # each once
    assert loc.status()['passed_retraced'] == 1
    for p in passages:
        if p.crossing_id == 'X03':
            assert 'position_uncertain' in p.flags and not p.complete      # sigma above the limit: never healthy
            assert abs(origin_error_m(sc, p)) < 3.0 * p.position_sigma_m
        if p.complete:
            assert abs(origin_error_m(sc, p)) < 0.05


def test_the_sigma_limit_test_from_the_trace_is_the_projected_one():
    """`Retracer._above_limit` (decided from the trace of the position covariance unless it is
    near the limit) says what the projection along and across the running direction says, for
    random covariances from far below to far above the limit, and on both sides of it exactly."""
    f = PositionFilter()
    f.initialized = True
    limit = 2.0
    retracer = Retracer(register([500.0]), f.config, 5.0, 30.0, 30.0, limit)
    rng = np.random.default_rng(13)
    seen = set()
    for _ in range(3000):
        A = rng.normal(size=(2, 2)) * rng.choice([0.1, 1.0, 1.5, 2.0, 3.0])
        f.P = np.eye(NS)
        f.P[:2, :2] = A @ A.T
        f.x[PSI] = rng.uniform(-math.pi, math.pi)
        f.motion_sign = int(rng.choice([1, -1]))
        want = max(f.sigmas_along_left_m(f.motion_heading_rad)) > limit
        assert retracer._above_limit(f) == want
        seen.add(want)
    assert seen == {True, False}
    # just below and just above the limit, the larger sigma along the running direction
    f.x[PSI], f.motion_sign = 0.3, 1
    u, v = np.array([math.sin(0.3), math.cos(0.3)]), np.array([-math.cos(0.3), math.sin(0.3)])
    for sigma_m, want in ((limit * (1 - 1e-9), False), (limit * (1 + 1e-9), True)):
        f.P[:2, :2] = sigma_m ** 2 * np.outer(u, u) + 0.5 * np.outer(v, v)
        assert retracer._above_limit(f) == want
