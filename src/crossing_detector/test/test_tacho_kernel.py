"""The compiled tacho step (`tacho_kernel`, `trigger_kernel`) against the Python steps it replaced,
kept here as reference models (dicts for the trigger's armed/quiet crossings, the filter's
odometer bookkeeping on Python floats), on generated readings: the same firings in the same order,
the same armed crossings in the same order, bit-identical filter states."""
import math

import numpy as np
import pytest

from crossing_detector import fusion_kernel, tacho_kernel as tk
from crossing_detector.fusion import PositionFilter
from crossing_detector.fusion_kernel import SCALE
from crossing_detector.geodesy import LocalPlane, heading_unit
from crossing_detector.pass_trigger import PassageTrigger, RegisterPlane, Triggered, gate_limits
from crossing_detector.register import Crossing, Register


class ReferenceTrigger:
    """`PassageTrigger.step` as it was in Python (issue 19, before the compiled step)."""

    def __init__(self, en, unit, lateral_tolerance_m, max_heading_error_deg, rearm_m, margin_m):
        self.en, self.unit = en, unit
        self.lateral_tolerance_m, self.rearm_m, self.margin_m = lateral_tolerance_m, rearm_m, margin_m
        self.max_heading_error_rad = math.radians(max_heading_error_deg)
        self.armed: dict[int, tuple[str, float]] = {}
        self.quiet: dict[int, str] = {}
        self.centre, self.radius, self.frames = None, 0.0, []

    def near_candidates(self, east, north, reach_m):
        c = self.centre
        if c is None or math.hypot(east - c[0], north - c[1]) + reach_m > self.radius:
            self.centre, self.radius = (east, north), reach_m + self.margin_m
            d = np.hypot(self.en[:, 0] - east, self.en[:, 1] - north)
            self.frames = [(int(i), *self.en[i], *self.unit[i]) for i in np.flatnonzero(d <= self.radius)]
        return self.frames

    def step(self, east, north, heading, trigger_m, lateral_sigma_m, heading_sigma_rad, reversal_fire_m):
        armed, quiet = self.armed, self.quiet
        reach_m = math.hypot(self.rearm_m + trigger_m, max(self.lateral_tolerance_m, 3.0 * lateral_sigma_m))
        if not (self.near_candidates(east, north, reach_m) or armed or quiet):
            return []
        reach = self.rearm_m + trigger_m
        mx, my = math.sin(heading), math.cos(heading)
        tol, min_cos = gate_limits(self.lateral_tolerance_m, self.max_heading_error_rad, lateral_sigma_m,
                                   heading_sigma_rad)
        near = {}
        for i, e, n, ux, uy in self.frames:
            dx, dy = east - e, north - n
            along = dx * ux + dy * uy
            if abs(along) <= reach:
                cos_dir = ux * mx + uy * my
                abeam = abs(-dx * uy + dy * ux) <= tol and abs(cos_dir) >= min_cos
                near[i] = ('facing', along, abeam) if cos_dir >= 0 else ('trailing', -along, abeam)
        for i in list(quiet):
            if i not in near or near[i][0] != quiet[i]:
                del quiet[i]
        out = []
        for i in list(armed):
            if i not in near or near[i][0] != armed[i][0]:
                direction, along = armed.pop(i)
                if i in near and near[i][2] and along >= reversal_fire_m:
                    out.append(Triggered(i, direction, on_reversal=True))
        for i, (direction, along, abeam) in near.items():
            if i in quiet:
                continue
            if along < trigger_m:
                armed[i] = (direction, along)
            elif abeam and armed.get(i, ('',))[0] == direction:
                del armed[i]
                quiet[i] = direction
                out.append(Triggered(i, direction))
        return out

    def mark_passed(self, trig):
        self.quiet[trig.index] = trig.direction
        self.armed.pop(trig.index, None)


def _register(rng, n):
    """`n` crossings in clusters of a few, 20-150 m apart, each with its own through-route heading."""
    plane = LocalPlane(52.0, 4.0)
    e, nn = np.cumsum(rng.uniform(20.0, 150.0, n)) * 0.7, rng.normal(0.0, 40.0, n)
    lat, lon = plane.to_latlon(e, nn)
    crossings = tuple(Crossing(f'C{i}', 't', float(lat[i]), float(lon[i]), float(rng.uniform(0, 360)), 'left')
                      for i in range(n))
    return Register(crossings), plane


def _armed_state(trigger: PassageTrigger) -> tuple[list, dict]:
    st = trigger.state
    idx = st.lists[2 - 1, :st.meta_i[2]].tolist()         # the armed list, in arming order
    return ([(i, {1: 'facing', -1: 'trailing'}[st.dirs[0, i]], float(st.vals[0, i])) for i in idx],
            {i: trigger.quiet_for(i) for i in range(len(st.frames)) if trigger.quiet_for(i)})


@pytest.mark.parametrize('seed', [1, 2, 3])
def test_the_compiled_trigger_step_is_the_python_step(seed):
    """Runs along and across every crossing of a generated register, both ways, with reversals,
    GPS-like jumps, a trigger line and sigmas that move, and crossings marked passed elsewhere."""
    rng = np.random.default_rng(seed)
    reg, plane = _register(rng, 30)
    geometry = RegisterPlane(reg, plane)
    trigger = PassageTrigger(geometry, 5.0, 30.0, 30.0)
    ref = ReferenceTrigger(geometry.en, geometry.unit, 5.0, 30.0, 30.0, PassageTrigger.CANDIDATE_MARGIN_M)
    fired = 0
    for i in rng.permutation(len(reg)):
        h = geometry.heading_rad[i] + (math.pi if rng.random() < 0.5 else 0.0) + rng.normal(0.0, 0.1)
        u = heading_unit(h)
        start = geometry.en[i] - 60.0 * u + rng.normal(0.0, 3.0, 2)
        x, sign = 0.0, 1.0
        for _ in range(160):
            x += sign * rng.uniform(0.5, 1.5)
            turned = rng.random() < 0.02
            if turned:
                sign = -sign
            p = start + x * u + (rng.normal(0.0, 4.0, 2) if rng.random() < 0.03 else 0.0)
            args = (float(p[0]), float(p[1]), float(h if sign > 0 else h + math.pi), float(rng.uniform(0.0, 6.0)),
                    float(rng.exponential(1.5)), float(rng.exponential(0.05)),
                    float(rng.uniform(-2.0, 8.0)) if turned else math.inf)
            want = ref.step(*args)
            got = trigger.step(np.array(args[:2]), *args[2:])
            assert got == want
            fired += len(got)
            if rng.random() < 0.01:
                trig = Triggered(int(rng.integers(len(reg))), 'facing' if rng.random() < 0.5 else 'trailing')
                ref.mark_passed(trig)
                trigger.mark_passed(trig)
            armed, quiet = _armed_state(trigger)
            assert armed == [(i, d, a) for i, (d, a) in ref.armed.items()] and quiet == ref.quiet
    assert fired > 20                      # the runs did fire (both ways, some on reversals)


class ReferenceOdometer:
    """`PositionFilter.odometer` and its prediction as they were in Python (bookkeeping on floats,
    the history in a list), driving `fusion_kernel.predict`."""

    def __init__(self, f: PositionFilter):
        self.cfg, self.x, self.P = f.config, f.x.copy(), f.P.copy()
        self.source, self.last_raw, self.odo, self.d_state = None, None, 0.0, None
        self.slack, self.unobserved, self.sign, self.state_ns, self.out_of_order = 0.0, 0.0, 1, None, 0
        self.history: list[tuple[int, float]] = []
        self.speed = None

    def odometer(self, t_ns, distance_m, direction, speed_mps, source, initialized):
        if source != self.source:
            self.source, self.last_raw = source, None
        delta = 0.0 if self.last_raw is None else distance_m - self.last_raw
        known = direction in (1, -1)
        if known:
            delta = abs(delta) * direction
        sign = direction if known else (1 if delta >= 0 else -1)
        if speed_mps is not None and math.isfinite(speed_mps):
            self.speed = abs(speed_mps) * sign
        latest = self.history[-1][0] if self.history else 0
        if self.last_raw is None:
            self.last_raw = distance_m
            if not self.history or t_ns > latest:
                self.history.append((t_ns, self.odo))
            return
        if t_ns <= latest:
            self.out_of_order += t_ns < latest or distance_m != self.last_raw
            return
        self.last_raw = distance_m
        if delta:
            self.sign = 1 if delta > 0 else -1
        self.odo += delta
        self.history.append((t_ns, self.odo))
        if initialized:
            if self.d_state is None:
                self.d_state = self.odo
            self.predict(self.odo - self.d_state)
            self.d_state, self.state_ns = self.odo, t_ns

    def predict(self, dd):
        if dd == 0.0:
            return
        cfg, scaled = self.cfg, self.source != 'gps'
        noise = cfg.odometer_noise_m_per_sqrt_m if scaled else cfg.gps_odometer_noise_m_per_sqrt_m
        a = abs((self.x[SCALE] if scaled else 1.0) * dd)
        ell, L0 = cfg.curvature_length_m, self.unobserved
        self.unobserved = L1 = L0 + a
        unseen = (2.0 * (0.5 / cfg.min_curve_radius_m) ** 2 * cfg.curvature_length_m
                  * (L1 - L0 + ell * (math.exp(-L1 / ell) - math.exp(-L0 / ell))))
        self.slack = fusion_kernel.predict(
            self.x, self.P, float(dd), scaled, self.slack, ell, noise, cfg.lateral_noise_m_per_sqrt_m,
            cfg.heading_noise_rad_per_sqrt_m ** 2 * a + unseen, cfg.curvature_sigma_per_m, cfg.scale_noise_per_sqrt_m)


@pytest.mark.parametrize('seed', [4, 5])
def test_the_compiled_odometer_is_the_python_odometer(seed):
    """Readings forward and back, unsigned and signed, repeated and out of order, with and without
    speed, a GPS-speed stretch (a change of source), before and after the filter is initialised,
    past the history's compaction: the same state, history and counters, bit for bit."""
    from crossing_detector.fusion_config import FusionConfig
    rng = np.random.default_rng(seed)
    f = PositionFilter(FusionConfig(history_size=64))
    f.x[SCALE] = 1.0 + rng.normal(0.0, 0.01)
    f.P = np.diag(rng.uniform(0.01, 1.0, 7)) + 0.001
    ref = ReferenceOdometer(f)
    t, d = 1_700_000_000_000_000_000, 100.0
    for k in range(600):
        t += int(rng.choice([0, -5_000_000, 20_000_000, 20_000_001], p=[0.05, 0.05, 0.6, 0.3]))
        d += float(rng.choice([0.0, rng.uniform(0.0, 0.5), -rng.uniform(0.0, 0.5)], p=[0.1, 0.7, 0.2]))
        direction = int(rng.choice([0, 1, -1]))
        speed = None if rng.random() < 0.2 else (math.nan if rng.random() < 0.1 else float(rng.uniform(-20, 20)))
        source = 'gps' if 300 <= k < 340 else 'tacho'
        initialized = k >= 50
        f.initialized = initialized
        ref.odometer(t, d, direction, speed, source, initialized)
        f.odometer(t, d, direction, speed, source)
        assert f.x.tobytes() == ref.x.tobytes() and f.P.tobytes() == ref.P.tobytes()
        assert (f.slack_m, f.unobserved_m, f.motion_sign, f.state_ns) == (ref.slack, ref.unobserved, ref.sign,
                                                                           ref.state_ns)
        assert f.odometer_m == (ref.odo if ref.d_state is None else ref.d_state)
        assert f.stats.out_of_order_odometer == ref.out_of_order and f.history.speed_mps == ref.speed
        ts, ds = f.history.arrays()
        assert list(zip(ts.tolist(), ds.tolist())) == ref.history[-64:] and f.history.latest == ref.history[-1]
    assert ref.out_of_order > 0 and len(ref.history) > 128    # both paths were exercised


def test_the_whole_step_is_the_filter_then_the_trigger():
    """`tacho_kernel.step` in one call (its arrays packed into two buffers) = `PositionFilter.odometer`,
    then `PassageTrigger.step` on the filter's heading, sigmas and trigger distance (the Python API),
    reading by reading."""
    rng = np.random.default_rng(6)
    reg, plane = _register(rng, 12)
    geometry = RegisterPlane(reg, plane)
    lk = np.array([1.0, 3.0, 0.3, 2.0, 1.1, 4.2, 0.25])
    pairs = []
    for _ in range(2):
        f = PositionFilter()
        f.initialized, f.x[SCALE] = True, 1.0
        f.x[:3] = [geometry.en[0, 0] - 50.0, geometry.en[0, 1], 1.2]
        pairs.append((f, PassageTrigger(geometry, 5.0, 30.0, 30.0)))
    (fa, ta), (fb, tb) = pairs
    holder = type('Holder', (), {})()
    holder.lk = lk
    buffers = tk.pack([*fa.kernel_slots(), *ta.state.slots(), (holder, 'lk')])
    assert holder.lk.base is buffers[0] and fa.history._t.base is buffers[1]    # rebound to views, not copies
    t, d, sign, fired = 1_700_000_000_000_000_000, 0.0, 1, 0
    for k in range(3000):
        t += 20_000_000
        direction = -1 if 1200 <= k < 1500 else 1
        d += 0.4
        code = tk.step(fa.x, fa.P, *buffers, t, d, direction, 15.0, True, True, sign)
        fb.odometer(t, d, direction, 15.0)
        turned = fb.motion_sign != sign
        h = fb.motion_heading_rad
        sigma_m, sigma_lat = fb.sigmas_along_left_m(h)
        want = tb.step(fb.x, h, tk.trigger_distance_m(lk, sigma_m, fb.motion_sign), sigma_lat, fb.heading_sigma_rad,
                       tk.reversal_fire_m(lk, fb.motion_sign) if turned else math.inf)
        assert bool(code & tk.TURNED) == turned and ta.fired(code // tk.FIRED) == want
        assert fa.x.tobytes() == fb.x.tobytes() and fa.P.tobytes() == fb.P.tobytes()
        sign, fired = fb.motion_sign, fired + len(want)
        if k % 97 == 0:                    # the heading wanders over the crossings
            fa.x[2] = fb.x[2] = float(rng.uniform(-math.pi, math.pi))
        if k % 400 == 0:
            fa.x[:2] = fb.x[:2] = geometry.en[int(rng.integers(len(reg)))] - 40.0 * heading_unit(fb.x[2])
    assert fired > 0
