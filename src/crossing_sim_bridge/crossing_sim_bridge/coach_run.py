"""One simulated measurement run, ROS-free: the time-ordered stream of what the coach's sensors
would deliver on a scenario's route (thesis 4.2.1, 5.2.1: axle-box accelerometers at 25.6 kHz,
roof GPS antenna, tachometer), plus the truth to score the onboard chain against.

Frames and signs
- `p` = distance travelled since the start [m] (`kinematics.Motion`: never decreasing, 0 speed at
  stops); the GPS antenna is at route distance s = start_m + sign * p, sign = +1 for a forward
  run (first -> last point); with `route.reverse_at_m` it runs back after the reversal
  (`Scenario.route_s`, `Scenario.legs`), the coach keeps its orientation on the track.
- An axle with `offset_from_gps_m` o (positive towards the coach's front) runs at p + f * o,
  f = +1 when the coach's front leads (`coach.front_leading`; after a reversal the other end
  leads). The leading wheel is the instrumented axle furthest ahead in the running direction
  (thesis 4.3.3); the tacho direction flips at the reversal.
- Channel sides are seen in the coach's forward direction; rails ('left'/'right') here are seen
  looking towards increasing route distance. A crossing's `nose_side` is seen from its closure
  rail towards its nose tip (the register's convention), and the train runs closure -> nose when
  the crossing is facing (thesis 4.3.2).

Stream
- ABA blocks of `block_samples` samples, all channels: plain-track vibration
  (`aba_acquisition.track_vibration.TrackVibration`, speed-dependent), welds (`welds`), and the
  synthesized crossing response on the channels of the wheels running over the nose rail,
  placed so that each wheel's impact sample sits where that wheel reaches the impact position.
  Generated block by block: memory does not grow with the run.
- GPS fixes and velocity at `gps.rate_hz` (Gauss-Markov position error of `sigma_m`,
  NO_FIX during outages, offset by `gps.jumps` while still claiming the usual accuracy), tachometer readings at
  `tacho.rate_hz` from pulses of the true wheel
  (diameter * (1 + wheel_diameter_error)) counted with the nominal diameter.
- An event's `time_ns` is when the reading is complete (a block: after its last sample), the
  log time of a bag and the publish schedule of the bridge; the payload carries the header stamp.
"""
from __future__ import annotations

import dataclasses
import functools
import heapq
import json
import math
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Callable, Iterator

import numpy as np
from scipy.signal.windows import tukey

from aba_acquisition import topics
from aba_acquisition.channels import Block, sample_stamp_ns
from aba_acquisition.tacho import (DIRECTION_FORWARD, DIRECTION_REVERSE, Odometer, TachoReading,
                                   distance_per_pulse_m)
from aba_acquisition.track_vibration import TrackVibration

from .passage_cache import PassageSource
from .route import offset_latlon
from .scenario import CrossingSpec, Scenario
from .welds import plan_welds, weld_response

#: sensor_msgs/NavSatStatus and NavSatFix constants
STATUS_NO_FIX, STATUS_FIX, SERVICE_GPS = -1, 0, 1
COVARIANCE_TYPE_UNKNOWN, COVARIANCE_TYPE_DIAGONAL_KNOWN = 0, 2
#: share of a passage tapered at each end so it joins the background without a step
PASSAGE_TAPER = 0.2


def _flip(side: str) -> str:
    return 'right' if side == 'left' else 'left'


@dataclass(frozen=True)
class SimFix:
    stamp_ns: int
    latitude_deg: float          # NaN without fix
    longitude_deg: float
    altitude_m: float
    status: int                  # STATUS_FIX | STATUS_NO_FIX
    covariance_m2: tuple         # 3x3 ENU row-major
    covariance_type: int


@dataclass(frozen=True)
class SimVelocity:
    stamp_ns: int
    east_mps: float
    north_mps: float


@dataclass(frozen=True)
class SimTacho:
    reading: TachoReading        # stamp = latest pulse edge; distance signed in the coach frame
    pulses_per_revolution: int
    wheel_diameter_m: float      # nominal: what the tacho uses for distance


@dataclass(frozen=True)
class Event:
    time_ns: int                 # when the reading is available (bag log time, publish schedule)
    topic: str                   # its name in `aba_acquisition.topics`
    payload: object              # Block | SimFix | SimVelocity | SimTacho


@dataclass(frozen=True)
class Impact:
    """Truth for one instrumented wheel passing one crossing."""

    crossing_id: str
    crossing_type: str
    state: str
    fe_file: str
    direction: str               # facing | trailing
    wheel: str                   # leading | rear
    axle: int
    side: str                    # coach-frame side of the wheel over the nose
    channels: tuple[str, ...]    # channels carrying the response (vertical and longitudinal)
    time_ns: int                 # stamp of the impact sample
    sample_index: int            # index of the impact sample in the ABA stream
    s_m: float                   # route distance of the impact
    distance_from_nose_m: float  # along the running direction, + after the nose tip
    nose_s_m: float
    speed_mps: float             # train speed at the impact
    passage_speed_mps: float     # speed the inserted passage was computed at (synthesis step, FE file)
    peak_force_n: float          # peak contact force of the passage (0 when an FE file has none)
    gain: float                  # amplitude factor applied (rear wheel, scatter)


@dataclass
class _Insertion:
    start: int                   # stream sample index of the waveform's first sample
    rows: np.ndarray             # channel rows
    row_gains: np.ndarray        # (rows, 1)
    make: Callable[[], np.ndarray] | None = None
    wave: np.ndarray | None = None

    @property
    def end(self) -> int:
        return self.start + (self.wave.size if self.wave is not None else 0)


class CoachRun:
    """Plans a scenario's run (synthesizing its passages) and streams its events."""

    def __init__(self, scenario: Scenario, passages: PassageSource | None = None,
                 cache_dir: str | Path | None = None) -> None:
        self.sc = scenario
        self.passages = passages or PassageSource(scenario.sample_rate_hz, cache_dir)
        coach = scenario.coach
        self.channels = coach.channels
        self._f = 1 if coach.front_leading else -1
        self.fs = scenario.sample_rate_hz
        self.duration_s = scenario.duration_s
        self.n_blocks = int(self.duration_s * self.fs) // scenario.block_samples
        self.n_samples = self.n_blocks * scenario.block_samples
        # instrumented wheels and their offsets from the antenna towards the coach's front [m]
        self._axles = sorted({c.axle for c in self.channels if c.axis == 'vertical'})
        self._offset = {c.axle: c.offset_from_gps_m for c in self.channels}
        self._front_route = scenario.sign * self._f      # route direction the coach's front faces
        self._crossing_route_rail = {c.id: self._nose_rail(c) for c in scenario.crossings}
        lo, hi = scenario.span_m
        self.welds = plan_welds(scenario.welds, lo - 20.0, hi + 20.0,
                                [(c.id, c.position_m, self._crossing_route_rail[c.id]) for c in scenario.crossings],
                                scenario.seed)
        self.impacts: tuple[Impact, ...] = ()
        self._crossing_insertions: list[_Insertion] = []
        self._plan_crossings()

    # ------------------------------------------------------------------ geometry
    def route_rail(self, coach_side: str) -> str:
        """Rail (seen towards increasing route distance) under a coach-frame side."""
        same = (self._f == 1) == (self.sc.sign == 1)
        return coach_side if same else _flip(coach_side)

    def _nose_rail(self, c: CrossingSpec) -> str:
        heading_along_route = (c.orientation == 'facing') == (self.sc.sign == 1)
        return c.nose_side if heading_along_route else _flip(c.nose_side)

    def heading_deg(self, c: CrossingSpec) -> float:
        """Register heading: through route from closure rail to nose tip (thesis 4.3.2)."""
        h = self.sc.route.heading_deg(c.position_m)
        return h if (c.orientation == 'facing') == (self.sc.sign == 1) else (h + 180.0) % 360.0

    def _leg_axles(self, leg: int) -> tuple[dict[int, float], dict[int, str]]:
        """Per instrumented axle in a leg: running offset ahead of the antenna [m], wheel name."""
        r = self.sc.legs[leg][3]
        run_offset = {a: r * self._front_route * self._offset[a] for a in self._axles}
        lead = max(self._axles, key=lambda a: run_offset[a])
        return run_offset, {a: 'leading' if a == lead else 'rear' for a in self._axles}

    def _p_of_route(self, s_m: float, axle: int, leg: int = 0) -> float:
        """Travelled distance at which `axle` is at route distance `s_m` in a leg."""
        p0, _, s0, r = self.sc.legs[leg]
        return p0 + r * (s_m - s0) - self._leg_axles(leg)[0][axle]

    def _wheel_rows(self, axle: int, rail: str) -> tuple[np.ndarray, np.ndarray]:
        rows = [i for i, c in enumerate(self.channels) if c.axle == axle and self.route_rail(c.side) == rail]
        gains = [1.0 if self.channels[i].axis == 'vertical' else self.sc.coach.longitudinal_gain for i in rows]
        return np.asarray(rows, dtype=int), np.asarray(gains, dtype=np.float32)[:, None]

    # ------------------------------------------------------------------ planning
    def _plan_crossings(self) -> None:
        sc, kin = self.sc, self.sc.kinematics
        rng = np.random.default_rng([sc.seed, 0xC055])
        impacts = []
        for (leg, (p0, p1, _, r)), c in ((lg, c) for lg in enumerate(sc.legs) for c in sc.crossings):
            rail = self._crossing_route_rail[c.id]
            if leg:                          # back after the reversal: the other orientation
                c = dataclasses.replace(c, orientation='trailing' if c.orientation == 'facing' else 'facing')
            for axle, wheel in self._leg_axles(leg)[1].items():
                p_nose = self._p_of_route(c.position_m, axle, leg)
                if not p0 <= p_nose - sc.synthesis.before_m or p_nose + sc.synthesis.after_m > p1:
                    raise ValueError(f'crossing {c.id!r}: the wheel of axle {axle} does not pass it completely '
                                     f'during the run; move it further from the run\'s ends (and the reversal)')
                v_nose = float(kin.speed_at_distance(p_nose))
                speed = max(round(v_nose / sc.synthesis.speed_step_mps) * sc.synthesis.speed_step_mps,
                            sc.synthesis.speed_step_mps)
                passage = self.passages.get(c, speed, sc.synthesis)
                t_imp = float(kin.time_at(p_nose + passage.impact_position_m))
                idx = int(round(t_imp * self.fs))
                gain = (1.0 if wheel == 'leading' else sc.coach.rear_wheel_gain) \
                    * float(np.exp(rng.normal(0.0, sc.synthesis.gain_sigma)))
                rows, row_gains = self._wheel_rows(axle, rail)
                wave = (passage.aba_mps2 * np.float32(gain)
                        * tukey(passage.aba_mps2.size, PASSAGE_TAPER).astype(np.float32))
                self._crossing_insertions.append(_Insertion(idx - passage.impact_index, rows, row_gains, wave=wave))
                impacts.append(Impact(
                    crossing_id=c.id, crossing_type=c.type, state=c.state, fe_file=c.fe_file,
                    direction=c.orientation, wheel=wheel, axle=axle,
                    side=next(ch.side for ch in self.channels if ch.axle == axle and self.route_rail(ch.side) == rail),
                    channels=tuple(self.channels[i].name for i in rows),
                    time_ns=sample_stamp_ns(sc.start_time_ns, idx, self.fs), sample_index=idx,
                    s_m=c.position_m + r * passage.impact_position_m,
                    distance_from_nose_m=passage.impact_position_m, nose_s_m=c.position_m,
                    speed_mps=float(kin.state(t_imp)[1]), passage_speed_mps=passage.speed_mps,
                    peak_force_n=passage.peak_force_n, gain=gain))
        self._crossing_insertions.sort(key=lambda ins: ins.start)
        self.impacts = tuple(sorted(impacts, key=lambda i: i.sample_index))

    def _weld_insertions(self) -> list[_Insertion]:
        """Every wheel on every weld (waveforms made when the wheel gets there)."""
        sc, kin = self.sc, self.sc.kinematics
        out = []
        for w in self.welds:
            for axle in self._axles:
                for leg, (p0, p1, _, _) in enumerate(sc.legs):
                    p = self._p_of_route(w.s_m, axle, leg)
                    if not p0 <= p <= p1:
                        continue
                    t = float(kin.time_at(p))
                    rows, gains = self._wheel_rows(axle, w.rail)
                    v = float(kin.state(t)[1])
                    out.append(_Insertion(int(round(t * self.fs)), rows, gains,
                                          make=functools.partial(weld_response, w, sc.welds, v, self.fs)))
        out.sort(key=lambda ins: ins.start)
        return out

    # ------------------------------------------------------------------ streams
    def blocks(self) -> Iterator[Block]:
        """The ABA stream, block by block (flat memory)."""
        sc, n = self.sc, self.sc.block_samples
        vib = TrackVibration(len(self.channels), self.fs, seed=sc.seed)
        pending = list(heapq.merge(self._crossing_insertions, self._weld_insertions(), key=lambda i: i.start))
        nxt, active = 0, []
        for b in range(self.n_blocks):
            i0, i1 = b * n, (b + 1) * n
            v_end = float(self.sc.kinematics.state(i1 / self.fs)[1])
            data = vib.next_block(n, v_end) * np.float32(sc.background_level)
            while nxt < len(pending) and pending[nxt].start < i1:
                ins = pending[nxt]
                if ins.wave is None:
                    assert ins.make is not None   # an insertion has its wave or a maker
                    ins.wave = ins.make()
                active.append(ins)
                nxt += 1
            for ins in active:
                a, e = max(i0, ins.start), min(i1, ins.end)
                if a < e:   # so the wave is there (end > start)
                    assert ins.wave is not None
                    data[ins.rows, a - i0:e - i0] += ins.row_gains * ins.wave[a - ins.start:e - ins.start]
            still = []
            for ins in active:
                if ins.end > i1:
                    still.append(ins)
                elif ins.make is not None:
                    ins.wave = None          # a passed weld's waveform is not kept
            active = still
            yield Block(sequence=b, first_sample_index=i0, sample_rate_hz=self.fs,
                        stamp_ns=sample_stamp_ns(sc.start_time_ns, i0, self.fs), channels=self.channels,
                        data=data)

    def _stamp(self, t_s: float) -> int:
        return self.sc.start_time_ns + int(round(t_s * 1e9))

    def gps(self) -> Iterator[Event]:
        """Fixes of the roof antenna, each followed by the velocity when there is a fix."""
        sc, g = self.sc, self.sc.gps
        rng = np.random.default_rng([sc.seed, 0x6B5])
        period = 1.0 / g.rate_hz
        phi = math.exp(-period / g.correlation_s) if g.correlation_s > 0 else 0.0
        err = rng.normal(0.0, g.sigma_m, 2)
        var = max(g.sigma_m, 0.01) ** 2
        cov_fix = (var, 0.0, 0.0, 0.0, var, 0.0, 0.0, 0.0, 4.0 * var)
        nan = float('nan')
        fix_topic, vel_topic = topics.GPS_FIX.name, topics.GPS_VEL.name
        for k in range(int(self.duration_s * g.rate_hz) + 1):
            t = k * period
            if t > self.duration_s:
                break
            if k:
                err = phi * err + math.sqrt(1.0 - phi * phi) * rng.normal(0.0, g.sigma_m, 2)
            stamp = self._stamp(t)
            if any(s <= t < s + d for s, d in g.outages):
                yield Event(stamp, fix_topic, SimFix(stamp, nan, nan, nan, STATUS_NO_FIX, (0.0,) * 9,
                                                     COVARIANCE_TYPE_UNKNOWN))
                continue
            p, v = sc.kinematics.state(t)
            lat, lon, heading = sc.route.position(sc.route_s(float(p)))
            jump = [(e, n) for s, d, e, n in g.jumps if s <= t < s + d]
            de, dn = np.sum(jump, axis=0) if jump else (0.0, 0.0)
            lat_n, lon_n = offset_latlon(lat, lon, err[0] + de, err[1] + dn)
            course = math.radians(float(heading[0]) + (0.0 if sc.route_sign_at(float(p)) == 1 else 180.0))
            speed = float(v) + rng.normal(0.0, g.velocity_sigma_mps)
            yield Event(stamp, fix_topic, SimFix(stamp, float(lat_n[0]), float(lon_n[0]), sc.altitude_m,
                                                 STATUS_FIX, cov_fix, COVARIANCE_TYPE_DIAGONAL_KNOWN))
            yield Event(stamp, vel_topic, SimVelocity(stamp, speed * math.sin(course), speed * math.cos(course)))

    def tacho(self) -> Iterator[Event]:
        """Tachometer readings: pulses of the true wheel (diameter * (1 + wheel_diameter_error))
        counted by the tacho node's own `Odometer` with the nominal diameter."""
        sc, kin = self.sc, self.sc.kinematics
        ppr, d_nom = sc.tacho.pulses_per_revolution, sc.coach.wheel_diameter_m
        pulse_true_m = distance_per_pulse_m(d_nom * (1.0 + sc.coach.wheel_diameter_error), ppr)
        odo = Odometer(ppr, d_nom)
        out = DIRECTION_FORWARD if self._f == 1 else DIRECTION_REVERSE
        back = DIRECTION_REVERSE if out == DIRECTION_FORWARD else DIRECTION_FORWARD
        period_s, done = 1.0 / sc.tacho.rate_hz, 0
        for k in range(1, int(self.duration_s * sc.tacho.rate_hz) + 1):
            now = self._stamp(k * period_s)
            n = int(math.floor(float(kin.state(k * period_s)[0]) / pulse_true_m + 1e-9))
            p_pulse = np.arange(done + 1, n + 1) * pulse_true_m
            times_s = kin.time_at(p_pulse)
            for t, p in zip(times_s, p_pulse):
                odo.add_pulse(self._stamp(t), out if p <= sc.reverse_p_m else back)
            done = n
            yield Event(now, topics.TACHO.name, SimTacho(odo.reading(now), ppr, d_nom))

    def events(self) -> Iterator[Event]:
        """Every reading of the run in the order it becomes available."""
        def aba():
            for b in self.blocks():
                yield Event(sample_stamp_ns(self.sc.start_time_ns, b.end_sample_index, self.fs), topics.ABA_RAW.name, b)
        return heapq.merge(aba(), self.gps(), self.tacho(), key=lambda e: e.time_ns)

    # ------------------------------------------------------------------ truth and register
    def register(self) -> list:
        """The crossing register rows of this route (the localizer's input)."""
        from crossing_detector.register import Crossing
        out = []
        for c in self.sc.crossings:
            lat, lon, _ = self.sc.route.position(c.position_m)
            out.append(Crossing(id=c.id, type=c.type, lat_deg=float(lat[0]), lon_deg=float(lon[0]),
                                heading_deg=self.heading_deg(c), nose_side=c.nose_side, track=c.track))
        return out

    def write_register(self, path: str | Path) -> None:
        from crossing_detector.register import write_csv
        write_csv(self.register(), path)

    def write_geojson(self, path: str | Path) -> None:
        features = [{'type': 'Feature', 'geometry': {'type': 'Point', 'coordinates': [c.lon_deg, c.lat_deg]},
                     'properties': {'id': c.id, 'type': c.type, 'heading_deg': c.heading_deg,
                                    'nose_side': c.nose_side, 'track': c.track}} for c in self.register()]
        Path(path).write_text(json.dumps({'type': 'FeatureCollection', 'features': features}, indent=1))

    def truth(self) -> dict:
        sc = self.sc
        return {
            'scenario': sc.name, 'source': sc.source, 'seed': sc.seed, 'start_time_ns': sc.start_time_ns,
            'sample_rate_hz': self.fs, 'block_samples': sc.block_samples, 'n_blocks': self.n_blocks,
            'duration_s': self.n_samples / self.fs, 'direction': sc.direction, 'reverse_at_m': sc.reverse_at_m,
            'stops_s': [list(w) for w in sc.kinematics.stop_windows_s],
            'front_leading': sc.coach.front_leading,
            'channels': [asdict(c) for c in self.channels],
            'crossings': [{'id': c.id, 'type': c.type, 'position_m': c.position_m, 'state': c.state,
                           'fe_file': c.fe_file, 'orientation': c.orientation, 'nose_side': c.nose_side,
                           'heading_deg': self.heading_deg(c), 'track': c.track,
                           'lat_deg': float(sc.route.position(c.position_m)[0][0]),
                           'lon_deg': float(sc.route.position(c.position_m)[1][0])} for c in sc.crossings],
            'impacts': [{**asdict(i), 'channels': list(i.channels)} for i in self.impacts],
            'welds': [asdict(w) for w in self.welds],
        }

    def write_truth(self, path: str | Path) -> None:
        Path(path).write_text(json.dumps(self.truth(), indent=1))

    def write_outputs(self, truth: str = '', register: str = '', geojson: str = '') -> None:
        """Write whichever of the truth JSON, register CSV and GeoJSON have a path."""
        for path, write in ((truth, self.write_truth), (register, self.write_register),
                            (geojson, self.write_geojson)):
            if path:
                Path(path).parent.mkdir(parents=True, exist_ok=True)
                write(path)
