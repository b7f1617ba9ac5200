"""Position filter: GPS outage, multipath jumps, wheel diameter error, reverse running."""
import heapq
import math

import numpy as np
import pytest

from crossing_detector.fusion import FusionConfig, OdometerHistory, PositionFilter
from crossing_detector.geodesy import wrap_angle
from crossing_detector.localizer_sim import T0_NS, SimulatedRun, SimConfig

DEFAULT_FUSION = FusionConfig()


def run(cfg: SimConfig, fusion: FusionConfig = DEFAULT_FUSION, every_s: float = 1.0):
    """Feed tacho/fix/vel of a scenario to a filter; sample (t, along error, lateral error, along
    sigma, lateral sigma, heading error, heading sigma, trusted)."""
    sc = SimulatedRun(cfg)
    f = PositionFilter(fusion)
    fixes, vels = sc.gps()
    events = heapq.merge(((a, 0, ('t',) + tuple(r)) for a, *r in sc.tacho()),
                         ((a, 1, ('f',) + tuple(r)) for a, *r in fixes),
                         ((a, 2, ('v',) + tuple(r)) for a, *r in vels), key=lambda x: (x[0], x[1]))
    samples, next_s, results = [], every_s, []
    for a, _, ev in events:
        if ev[0] == 't':
            f.odometer(ev[1], ev[2], ev[4], ev[3])
        elif ev[0] == 'f':
            e, n = sc.plane.to_en(ev[2], ev[3])
            results.append((a, f.fix(ev[1], e, n, np.array(ev[4]).reshape(3, 3)[:2, :2])))
        else:
            f.velocity(ev[1], ev[2], ev[3])
        if f.initialized and a >= next_s:
            next_s += every_s
            t = (f.state_ns - T0_NS) * 1e-9
            e, n, h = sc.path.at(sc.antenna_s(t))        # errors along / across the true track
            err = f.position_en - np.array([e, n])
            h = float(h) if sc.motion_sign(t) > 0 else float(h) + math.pi
            u = np.array([math.sin(h), math.cos(h)])
            samples.append((a, float(err @ u), float(err @ [-u[1], u[0]]), f.sigma_along_m(h),
                            f.sigma_along_m(h + math.pi / 2), wrap_angle(f.motion_heading_rad - h),
                            math.sqrt(f.P[2, 2]), f.trusted))
    return sc, f, np.array(samples), results


STRAIGHT = dict(segments=((4000.0, 0.0),), out_and_back=False, end_s_m=3000.0, seed=4)


def test_scale_estimates_a_half_percent_diameter_error():
    sc, f, s, _ = run(SimConfig(**STRAIGHT, diameter_error=0.005))
    assert f.scale == pytest.approx(1 / 1.005, abs=3e-4)
    late = s[s[:, 0] > 60]
    assert np.sqrt(np.mean(late[:, 1] ** 2)) < 0.4         # 3 m GPS noise averaged by the odometer
    # the sigma is honest: errors mostly within 3 sigma
    assert np.mean(np.abs(late[:, 1]) < 3 * late[:, 3]) > 0.95


def test_outage_keeps_going_on_the_odometer_with_growing_sigma():
    sc, f, s, _ = run(SimConfig(**STRAIGHT, outage=(80.0, 60.0)))
    during = s[(s[:, 0] > 81) & (s[:, 0] < 140)]
    assert np.all(np.diff(during[:, 3]) > 0)                # uncertainty grows all through the outage
    assert during[-1, 3] > 2 * during[0, 3]
    assert np.max(np.abs(during[:, 1])) < 1.5               # 900 m on the odometer alone
    assert f.outage_s() < 1.0                                # fixes are back at the end
    after = s[s[:, 0] > 150]
    assert after[0, 3] < during[-1, 3]                      # the first fixes pull it in again
    assert np.max(np.abs(after[:, 1])) < 1.5


def test_outage_on_a_curve_reports_an_honest_sigma():
    segs = ((600.0, 0.0), (400.0, 1 / 1200), (600.0, 0.0), (2000.0, -1 / 2500))
    sc, f, s, _ = run(SimConfig(segments=segs, out_and_back=False, end_s_m=3000.0, seed=5,
                                outage=(50.0, 60.0)))
    during = s[(s[:, 0] > 51) & (s[:, 0] < 110)]
    assert np.mean(np.abs(during[:, 1]) <= 3 * during[:, 3]) > 0.9


@pytest.mark.parametrize('radius_m, speed_mps', [(300.0, 16.0), (150.0, 8.0), (600.0, 25.0)])
def test_a_curve_in_an_outage_is_covered_by_the_covariance(radius_m, speed_mps):
    """Dead reckoning runs straight through an S-curve of the tightest radius in a tunnel: the
    heading and lateral errors stay within 3 sigma (the curvature noise covers R >= 150 m), and the
    first fixes after it are taken at once."""
    turn = math.radians(60.0) * radius_m
    segs = ((40.0 * speed_mps, 0.0), (turn, 1 / radius_m), (turn, -1 / radius_m), (3000.0, 0.0))
    outage = (35.0, 2.2 * turn / speed_mps + 10.0)
    sc, f, s, _ = run(SimConfig(segments=segs, out_and_back=False, end_s_m=40.0 * speed_mps + 2 * turn + 900.0,
                                speed_mps=speed_mps, seed=7, outage=outage, gps_hz=10.0, gps_sigma_m=1.5))
    during = s[(s[:, 0] > outage[0] + 1) & (s[:, 0] < sum(outage))]
    assert np.max(np.abs(np.degrees(during[:, 5]))) > 30.0           # the straight prediction is far off
    assert np.all(np.abs(during[:, 5]) <= 3 * during[:, 6])           # heading error within 3 sigma
    assert np.all(np.abs(during[:, 2]) <= 3 * during[:, 4] + 1.0)     # lateral error within 3 sigma
    assert np.all(np.abs(during[:, 1]) <= 3 * during[:, 3] + 1.0)     # along-track too
    after = s[s[:, 0] > sum(outage) + 3.0]
    assert np.all(after[:, 7]) and np.max(np.abs(after[:, 1])) < 1.5  # the first fixes pull it in


def test_a_gps_course_is_compared_with_the_heading_at_its_own_stamp():
    """A course is processed after the odometer ran on (latency); on a curve the heading turned
    since its stamp, so comparing it with the current heading would bias the heading (and the
    lateral position) by curvature x lag distance: 0.9 deg here."""
    segs = ((300.0, 0.0), (2500.0, 1 / 500.0), (2000.0, 0.0))
    sc, f, s, _ = run(SimConfig(segments=segs, out_and_back=False, end_s_m=2700.0, speed_mps=25.0, seed=9,
                                gps_hz=10.0, gps_sigma_m=1.5, gps_latency_s=0.3))
    curve = s[(s[:, 0] > 25.0) & (s[:, 0] < 95.0)]
    assert abs(np.degrees(np.mean(curve[:, 5]))) < 0.3
    assert np.sqrt(np.mean(curve[:, 2] ** 2)) < 1.0


def test_a_landmark_after_a_tunnel_is_not_explained_by_a_lateral_move():
    """After 600 m of tunnel the position sigma is hundreds of metres; a found crossing 3 m further
    along than dead reckoning says, its track 10 deg off the estimate's heading, also says the
    antenna is on that track: the position moves along it, not to the side, and is pinned across."""
    f = PositionFilter()
    t, k, _ = _run_north(f, 4.0)
    for j in range(1, 601):                               # 60 s tunnel, straight, odometer only
        t += 100_000_000
        f.odometer(t, (k + j) * 1.0, 1, 10.0)
    assert f.sigma_along_m(math.pi / 2) > 20.0
    before = f.position_en
    assert f.along_track(math.radians(10.0), 3.0, 0.1, before)
    moved = f.position_en - before
    assert abs(moved[0]) < 0.8 and moved[1] == pytest.approx(3.0, abs=0.3)
    assert f.sigma_along_m(math.pi / 2) < 2.5                # it pins the lateral position too


def test_multipath_jumps_are_rejected():
    cfg = SimConfig(**{**STRAIGHT, 'seed': 6}, jumps=((60.0, 50.0, 1), (90.0, 30.0, 3)))
    sc, f, s, results = run(cfg)
    jump_fixes = {round(60.0 * cfg.gps_hz)} | {round(90.0 * cfg.gps_hz) + k for k in range(3)}
    by_time = {round((a - cfg.gps_latency_s) * cfg.gps_hz): r for a, r in results}
    assert all(by_time[k] == 'rejected' for k in jump_fixes)
    assert f.stats.fixes_rejected < len(jump_fixes) + 5      # hardly any honest fix rejected
    near = s[(s[:, 0] > 59) & (s[:, 0] < 95)]
    assert np.max(np.abs(near[:, 1])) < 1.0 and np.max(np.abs(near[:, 2])) < 1.5


def _run_north(f: PositionFilter, seconds: float, gps_east=lambda k: 0.0, t=T0_NS, k0=0):
    """10 m/s north for `seconds` with fixes at 10 Hz (east offset `gps_east(k)`), GPS course north."""
    cov, results = np.eye(2), []
    if k0 == 0:
        f.odometer(t, 0.0, 1)
        f.velocity(t, 0.0, 10.0)
        results.append(f.fix(t, gps_east(0), 0.0, cov))
    for k in range(k0 + 1, k0 + int(seconds * 10) + 1):
        t += 100_000_000
        f.odometer(t, k * 1.0, 1, 10.0)
        results.append(f.fix(t, gps_east(k), k * 1.0, cov))
        f.velocity(t, 0.0, 10.0)
    return t, k0 + int(seconds * 10), results


def test_a_gps_step_is_held_on_the_odometer_then_accepted_when_it_persists():
    f = PositionFilter(FusionConfig(max_gps_jump_s=2.0))
    t, k, first = _run_north(f, 4.0)
    assert first[0] == 'initialized'
    t, k, results = _run_north(f, 3.0, lambda k: 200.0, t, k)   # then GPS says 200 m east
    assert results[:19] == ['rejected'] * 19 and 'reset' in results[19:22]
    assert f.stats.jumps == 1 and f.stats.resets == 1
    assert f.position_en[0] == pytest.approx(200.0, abs=2.0)


def test_a_short_gps_jump_leaves_the_position_and_flags_it_untrusted():
    f = PositionFilter()
    t, k, _ = _run_north(f, 4.0)
    assert f.trusted
    t, k, results = _run_north(f, 1.0, lambda k: 30.0, t, k)
    assert set(results) == {'rejected'} and not f.trusted
    assert abs(f.position_en[0]) < 1.0                  # the odometer kept it on the track
    t, k, results = _run_north(f, 1.0, t=t, k0=k)
    assert set(results) == {'accepted'} and f.trusted and f.stats.resets == 0


@pytest.mark.parametrize('jump_m', [6.0, 30.0])
def test_a_gps_jump_of_a_few_sigma_is_a_step_too(jump_m):
    f = PositionFilter()
    t, k, _ = _run_north(f, 4.0)
    t, k, results = _run_north(f, 3.0, lambda k: jump_m, t, k)     # longer than max_consecutive_rejects
    assert 'reset' not in results and f.stats.jumps == 1 and not f.trusted
    assert abs(f.position_en[0]) < 1.0


@pytest.mark.parametrize('offset_s', [50.0, 80.0])
def test_a_long_gps_offset_is_never_trusted_and_good_fixes_are_taken_at_once(offset_s):
    """A 25 m offset for longer than the old 30 s adoption: dead reckoning (its covariance grown
    over 500-800 m, courses still good) rules it out all the time, so it is rejected and the state
    not trusted throughout; when it ends the fixes agree with dead reckoning and are accepted."""
    f = PositionFilter()
    t, k, _ = _run_north(f, 4.0)
    t, k, results = _run_north(f, 0.1, lambda k: 25.0, t, k)
    trusted = []
    for _ in range(int(offset_s)):
        t, k, r = _run_north(f, 1.0, lambda k: 25.0, t, k)
        results += r
        trusted.append(f.trusted)
    assert set(results) == {'rejected'} and not any(trusted)
    assert f.stats.jumps == 1 and f.stats.resets == 0
    assert abs(f.position_en[0]) < 1.0                   # the odometer kept it on the track
    t, k, results = _run_north(f, 1.0, t=t, k0=k)
    assert results[0] == 'accepted' and set(results) == {'accepted'} and f.trusted


def test_a_gps_step_dead_reckoning_cannot_rule_out_is_adopted():
    """A GPS step is held only while dead reckoning rules it out: the covariance grows without
    fixes (here no courses: heading random walk), and the offset is taken once it falls inside it."""
    f = PositionFilter(FusionConfig(max_gps_jump_s=1e6))
    t, k, _ = _run_north(f, 4.0)
    cov, results = np.eye(2), []
    for j in range(1, 3000):                              # 300 s, 3 km of fixes 6 m east, no course
        t += 100_000_000
        f.odometer(t, (k + j) * 1.0, 1, 10.0)
        results.append(f.fix(t, 6.0, (k + j) * 1.0, cov))
    assert results[0] == 'rejected' and 'accepted' in results and 'reset' not in results
    assert f.position_en[0] == pytest.approx(6.0, abs=1.5)


def test_fixes_off_after_an_outage_are_a_drift_not_a_gps_step():
    """After a long outage the dead-reckoned state may be off: a rejected fix then is no GPS step
    (its innovation may move by the error grown in the outage), so it re-initialises after
    `max_consecutive_rejects` fixes instead of being held as a jump."""
    f = PositionFilter(FusionConfig(curvature_sigma_per_m=1e-5, min_curve_radius_m=20000.0, max_consecutive_rejects=5))
    t, k, _ = _run_north(f, 4.0)
    for j in range(1, 1201):                              # 120 s tunnel: odometer only
        t += 100_000_000
        f.odometer(t, (k + j) * 1.0, 1, 10.0)
    k += 1200
    t, k, results = _run_north(f, 2.0, lambda k: 150.0, t, k)    # the track curved 150 m east
    assert f.stats.jumps == 0 and 'reset' in results
    assert f.position_en[0] == pytest.approx(150.0, abs=2.0)


def test_a_creeping_offset_resets_the_filter_to_gps():
    f = PositionFilter(FusionConfig(max_consecutive_rejects=5))
    t, k, _ = _run_north(f, 4.0)
    t, k, results = _run_north(f, 6.0, lambda j: 1.0 * (j - k), t, k)   # GPS creeps east at 10 m/s
    assert 'reset' in results and f.stats.jumps == 0
    assert f.stats.resets >= 1 and f.position_en[0] > 45.0      # follows GPS in reset steps


@pytest.mark.parametrize('error_deg', [20.0, 45.0, 120.0])
def test_a_heading_error_is_reset_from_the_gps_course(error_deg):
    f = PositionFilter()
    t, k, _ = _run_north(f, 4.0)
    f.x[2] += math.radians(error_deg)                  # a heading step the course gate rejects
    t, k, _ = _run_north(f, 3.0, t=t, k0=k)
    assert f.stats.heading_resets >= 1
    assert abs(math.degrees(f.heading_rad)) < 2.0
    assert abs(f.position_en[0]) < 2.0 and f.position_en[1] == pytest.approx(k * 1.0, abs=2.0)
    assert f.trusted


def _until_heading_reset(f: PositionFilter, t: int, k: int, gps_east, max_s: float = 3.0):
    """`_run_north` in 0.1 s steps until the filter resets its heading from the GPS course."""
    resets = f.stats.heading_resets
    for _ in range(int(max_s * 10)):
        t, k, _ = _run_north(f, 0.1, gps_east, t, k)
        if f.stats.heading_resets > resets:
            return t, k
    raise AssertionError('no heading reset')


def test_a_heading_step_keeps_the_position_the_filter_knew():
    """A heading step: the position is re-derived from the state the courses last agreed with, not
    taken from one fix, so a correlated GPS error of 2 sigma then (2 m east, inside the gate) is not
    adopted; trust waits for `trust_after_fixes` fixes as after any re-initialisation."""
    f = PositionFilter()
    t, k, _ = _run_north(f, 20.0)
    f.x[2] += math.radians(25.0)
    t, k = _until_heading_reset(f, t, k, lambda j: 2.0)
    assert abs(f.position_en[0]) < 0.7 and f.position_en[1] == pytest.approx(k * 1.0, abs=0.7)
    assert abs(math.degrees(f.heading_rad)) < 3.0 and not f.trusted
    assert f.sigma_along_m(0.5 * math.pi) >= abs(f.position_en[0]) / 3.0     # its lateral error within 3 sigma
    t, k, _ = _run_north(f, 1.1, lambda j: 2.0, t, k)
    assert f.trusted


def test_a_heading_step_with_gps_disagreeing_takes_the_fix():
    """If the latest fix contradicts the re-derived position too (here GPS moved 8 m east with the
    step), the position is re-initialised from the fix as before."""
    f = PositionFilter()
    t, k, _ = _run_north(f, 20.0)
    f.x[2] += math.radians(25.0)
    t, k = _until_heading_reset(f, t, k, lambda j: 8.0)
    assert f.position_en[0] == pytest.approx(8.0, abs=1.5) and f.stats.resets == 1


def test_a_first_fix_after_an_outage_is_confirmed_before_the_position_is_trusted():
    """After 60 s of dead reckoning the first fix (a 150 m correction the wide covariance lets pass
    the gate) re-initialises in effect: heading and curvature have not converged yet, so the state
    is trusted only after `trust_after_fixes` more fixes agree."""
    f = PositionFilter()
    t, k, _ = _run_north(f, 4.0)
    for j in range(1, 601):                               # 60 s tunnel: odometer only
        t += 100_000_000
        f.odometer(t, (k + j) * 1.0, 1, 10.0)
    k += 600
    assert f.trusted
    t, k, results = _run_north(f, 0.1, lambda j: 150.0, t, k)   # the track curved 150 m east
    assert results == ['accepted'] and not f.trusted and f.stats.resets == 0
    t, k, results = _run_north(f, 0.9, lambda j: 150.0, t, k)
    assert set(results) == {'accepted'} and not f.trusted
    t, k, _ = _run_north(f, 0.2, lambda j: 150.0, t, k)
    assert f.trusted


def test_reverse_running_keeps_the_coach_heading():
    f = PositionFilter()
    t = T0_NS
    f.odometer(t, 0.0, -1)
    f.velocity(t, 0.0, -10.0)                      # moving south, coach in reverse
    f.odometer(t + 1, -0.01, -1, 10.0)
    assert f.fix(t, 0.0, 0.0, np.eye(2)) == 'initialized'
    for k in range(1, 30):
        t += 100_000_000
        f.odometer(t, -1.0 * k, -1, 10.0)          # tacho counts the distance negative
        f.fix(t, 0.0, -1.0 * k, np.eye(2))
    assert f.motion_sign == -1
    assert abs(math.degrees(f.heading_rad)) < 3          # coach faces north
    assert abs(abs(math.degrees(f.motion_heading_rad)) - 180) < 3
    assert f.position_en[1] == pytest.approx(-29.0, abs=1.0)


def test_unsigned_tacho_with_direction_runs_backwards():
    f = PositionFilter()
    for k, d in enumerate([0.0, 1.0, 2.0, 3.0]):   # distance grows, but direction says reverse
        f.odometer(T0_NS + k * 100_000_000, d, -1)
    assert f.history.arrays()[1].tolist() == [0.0, -1.0, -2.0, -3.0]


def test_odometer_history_is_a_bounded_ring():
    h = OdometerHistory(8)
    for k in range(20):
        h.append(k * 10, float(k))
    t, d = h.arrays()
    assert len(h) == 8 and t.tolist() == [120, 130, 140, 150, 160, 170, 180, 190]
    assert h.distance_at(np.array([125, 190]))[0] == pytest.approx(12.5)
    h.speed_mps = 0.0                                    # stand-still: no extrapolation
    assert h.distance_at(np.array([10**9]))[0] == 19.0


def test_odometer_history_lookups_equal_interpolation_of_its_stamps():
    """distance_at / time_at over the kept float64 stamps equal np.interp over the stamps
    converted at the call, through several compactions, with stamps in ns since the epoch."""
    rng = np.random.default_rng(7)
    h = OdometerHistory(16)
    t_ns = 1_775_000_000_000_000_000 + np.cumsum(rng.integers(1, 40_000_000, 100))
    d_m = np.cumsum(rng.uniform(0.0, 0.5, 100))
    for k in range(100):
        h.append(int(t_ns[k]), float(d_m[k]))
        t, d = h.arrays()
        q = np.sort(rng.integers(int(t[0]) - 10**8, int(t[-1]), 5))
        want = np.interp(q.astype(np.float64), t.astype(np.float64), d)
        assert np.array_equal(h.distance_at(q), want)
        assert [h.distance_at_one(int(s)) for s in q] == want.tolist()
        assert [h.distance_at_one(int(s)) for s in t[[0, -1]]] == d[[0, -1]].tolist()   # at the ends
        h.speed_mps = 2.0                                                  # after the end: extrapolated
        assert h.distance_at_one(int(t[-1]) + 10**8) == h.distance_at(np.array([int(t[-1]) + 10**8]))[0]
        h.speed_mps = None
        for at in (None, int(q[-1])):                    # the rate: np.interp of the span's ends
            t1 = int(t[-1]) if at is None else min(at + 100_000_000, int(t[-1]))
            t0 = max(t1 - 200_000_000, int(t[0]))
            want_rate = 0.0 if t1 <= t0 else float(np.diff(np.interp([t0, t1], t.astype(np.float64), d))[0]
                                                   / ((t1 - t0) * 1e-9))
            assert h.rate_mps(at) == want_rate
        target = float(rng.uniform(d[0], d[-1]))
        assert h.time_at(target) == int(np.interp(target, d, t.astype(np.float64)))


@pytest.mark.parametrize('bad', [dict(step_gate_factor=0.5), dict(max_gps_jump_s=0.0), dict(course_reset_count=0)])
def test_recovery_settings_are_validated(bad):
    with pytest.raises(ValueError, match=next(iter(bad))):
        FusionConfig(**bad)


def test_fix_covariance_raises_the_smaller_eigenvalue_like_lapack():
    """The closed-form 2x2 eigenvalue of `_fix_covariance` against numpy's eigvalsh: symmetrised,
    the smaller eigenvalue raised to min_fix_sigma_m^2, the rest unchanged; bad input: default."""
    f = PositionFilter(FusionConfig())
    floor = f.config.min_fix_sigma_m ** 2
    rng = np.random.default_rng(3)
    for scale in (1e-4, 0.01, 1.0, 25.0, 1e4):
        for _ in range(50):
            A = rng.normal(size=(2, 2)) * scale
            cov = A @ A.T + rng.normal(size=(2, 2)) * 0.1 * scale ** 2     # not quite symmetric, maybe not PSD
            sym = 0.5 * (cov + cov.T)
            want = sym + np.eye(2) * max(0.0, floor - min(np.linalg.eigvalsh(sym))) if np.trace(cov) > 0 else \
                np.eye(2) * f.config.default_fix_sigma_m ** 2
            got = f._fix_covariance(cov)
            assert np.allclose(got, want, rtol=1e-12, atol=1e-12 * max(scale ** 2, floor))
            assert min(np.linalg.eigvalsh(got)) >= floor * (1 - 1e-9) - 1e-12 * scale ** 2
    default = np.eye(2) * f.config.default_fix_sigma_m ** 2
    for bad in (None, np.full((2, 2), np.nan), np.array([[np.inf, 0], [0, 1.0]]), -np.eye(2), np.zeros((2, 2))):
        assert np.array_equal(f._fix_covariance(bad), default)


def test_compiled_update_is_the_joseph_form_kalman_update():
    """`fusion_kernel.update` against the textbook NumPy expressions (gate on H P H' + gate_R,
    K = P H' (H P H' + R)^-1, Joseph-form covariance), 1- and 2-row measurements; a gated-out
    measurement changes nothing."""
    from crossing_detector import fusion_kernel
    rng = np.random.default_rng(5)
    for m in (1, 2):
        for _ in range(20):
            A = rng.normal(size=(7, 7))
            P = A @ A.T + 0.1 * np.eye(7)
            x = rng.normal(size=7)
            H = rng.normal(size=(m, 7))
            B = rng.normal(size=(m, m))
            R = B @ B.T + 0.5 * np.eye(m)
            y = rng.normal(size=m)
            S = H @ P @ H.T + R
            K = P @ H.T @ np.linalg.inv(S)
            d2 = float(y @ np.linalg.inv(S + R) @ y)            # gate_R = 2 R
            want_x = x + K @ y
            want_x[2] = math.atan2(math.sin(want_x[2]), math.cos(want_x[2]))
            IKH = np.eye(7) - K @ H
            want_P = IKH @ P @ IKH.T + K @ R @ K.T
            gx, gP = x.copy(), P.copy()
            assert fusion_kernel.update(gx, gP, y, H, R, 2 * R, d2 + 1e-9) == -1.0
            assert np.allclose(gx, want_x, rtol=1e-10, atol=1e-12) and np.allclose(gP, want_P, rtol=1e-10, atol=1e-12)
            gx, gP = x.copy(), P.copy()
            assert math.isclose(fusion_kernel.update(gx, gP, y, H, R, 2 * R, d2 * 0.999), d2, rel_tol=1e-10)
            assert np.array_equal(gx, x) and np.array_equal(gP, P)
            d2_own = float(y @ np.linalg.inv(S) @ y)          # gated by R itself (one inversion)
            assert math.isclose(fusion_kernel.update(x.copy(), P.copy(), y, H, R, R.copy(), d2_own * 0.999),
                                d2_own, rel_tol=1e-10)
            gx, gP = x.copy(), P.copy()
            assert fusion_kernel.update(gx, gP, y, H, R, R.copy(), d2_own * 1.001) == -1.0
            assert np.allclose(gx, want_x, rtol=1e-10, atol=1e-12) and np.allclose(gP, want_P, rtol=1e-10, atol=1e-12)
        F = rng.normal(size=(7, 7))
        assert np.allclose(fusion_kernel._fpft(F, P), F @ P @ F.T, rtol=1e-12, atol=1e-12)


def test_compiled_bias_decay_is_the_gauss_markov_step():
    """`fusion_kernel.decay_bias` against F P F' + Q with F the identity but `a` on the two bias
    states and Q = (1 - a^2) R_bias on their block, and x's bias states times `a`, the rest
    untouched (random states)."""
    from crossing_detector import fusion_kernel
    from crossing_detector.fusion_kernel import BE, BN
    rng = np.random.default_rng(11)
    for a in (0.0, 0.37, 0.999, 1.0):
        A = rng.normal(size=(7, 7))
        P = A @ A.T + 0.1 * np.eye(7)
        x = rng.normal(size=7)
        B = rng.normal(size=(2, 2))
        R_bias = B @ B.T
        F = np.eye(7)
        F[BE, BE] = F[BN, BN] = a
        Q = np.zeros((7, 7))
        Q[BE:BN + 1, BE:BN + 1] = (1.0 - a * a) * R_bias
        gx, gP = x.copy(), P.copy()
        fusion_kernel.decay_bias(gx, gP, a, R_bias)
        assert np.allclose(gP, F @ P @ F.T + Q, rtol=1e-13, atol=1e-14)
        assert np.allclose(gx, F @ x, rtol=0, atol=0)
