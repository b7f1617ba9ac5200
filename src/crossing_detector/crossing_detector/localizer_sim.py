"""A small, self-contained route generator for the localizer's tests and accuracy benchmark.

It is not the simulation bridge (crossing_sim_bridge synthesises physical ABA); it makes just what
the localizer needs, with known truth: a route of straights and arcs in a local plane, a coach
(GPS antenna at the centre, instrumented axles at known offsets) running it out and back (in
reverse on the way back), a tachometer with pulse-edge stamps and a wheel diameter that is off,
GPS fixes with Gaussian noise, an outage and multipath jumps, GPS velocity, and 25.6 kHz ABA
blocks with a damped 280 Hz + 550 Hz burst (thesis 4.3.2 bands) where each wheel lands on a
crossing nose (or drops onto the wing rail, trailing).
"""
from __future__ import annotations

import heapq
import math
from dataclasses import dataclass
from typing import Any, Iterator, Sequence

import numpy as np

from aba_acquisition.channels import Block, ChannelInfo

from .geodesy import LocalPlane
from .localizer_records import FixInput, LocalizerInput, TachoInput, VelocityInput
from .register import Crossing

T0_NS = 1_700_000_000_000_000_000


@dataclass(frozen=True)
class SimCrossing:
    s_m: float                    # route distance of the nose tip
    facing_along_route: bool      # True: heading = route heading (facing when running up the route)
    nose_side: str = 'left'
    type: str = '54E1-1:9'


@dataclass
class SimConfig:
    segments: Sequence[tuple[float, float]] = ((3000.0, 0.0),)  # (length_m, curvature_1pm) pieces
    crossings: Sequence[SimCrossing] = ()
    speed_mps: float = 15.0
    accel_mps2: float = 0.5
    out_and_back: bool = True        # run to the end, stop, come back in reverse
    start_s_m: float = 20.0
    end_s_m: float | None = None     # turn-around (default: route end - 20 m)
    stop_s: float = 5.0              # dwell at the turn-around
    stops: Sequence[tuple[float, float]] = ()   # (antenna route distance, dwell_s) on the way out
    lat0_deg: float = 52.0
    lon0_deg: float = 4.4
    route_heading_deg: float = 60.0
    channel_offsets_m: tuple[float, float] = (10.75, 8.25)   # axle 1, axle 2 from the antenna
    fs_hz: float = 25600.0
    block_samples: int = 1280
    noise_mps2: float = 3.0
    burst_mps2: tuple[float, float] = (120.0, 50.0)        # 280 Hz and 550 Hz amplitudes
    burst_decay_s: tuple[float, float] = (0.006, 0.003)
    impact_offset_m: float = 0.25       # truth: facing past the tip, trailing before it
    impact_jitter_m: float = 0.02       # truth varies per wheel passage (uniform +-)
    tacho_hz: float = 100.0
    pulses_per_rev: int = 200
    wheel_diameter_m: float = 0.92      # true
    diameter_error: float = 0.005       # the tacho believes diameter * (1 + error)
    gps_hz: float = 5.0
    gps_sigma_m: float = 3.0
    gps_correlation_s: float = 0.0      # Gauss-Markov correlation time of the GPS error (0: white)
    gps_latency_s: float = 0.08
    outage: tuple[float, float] | None = None   # (start_s, duration_s) after the run start
    jumps: Sequence[tuple[float, float, int]] = ()  # (time_s, jump_m, n_fixes): multipath
    vel_sigma_mps: float = 0.1
    seed: int = 1
    gaps: Sequence[int] = ()            # ABA block sequence numbers to drop
    clip_range_mps2: float = 500.0


@dataclass(frozen=True)
class TruthImpact:
    crossing_id: str
    direction: str
    channel_name: str
    wheel: str
    stamp_ns: int
    impact_s_m: float        # route distance of the impact


class _Path:
    """Route of straights and arcs, tabulated every 0.25 m."""

    def __init__(self, segments, heading0_deg: float) -> None:
        ds = 0.25
        lengths = [float(L) for L, _ in segments]
        self.length_m = sum(lengths)
        s = np.arange(0.0, self.length_m + ds, ds)
        kappa = np.zeros_like(s)
        start = 0.0
        for L, k in segments:
            kappa[(s >= start) & (s < start + L)] = k
            start += L
        heading = math.radians(heading0_deg) + np.concatenate([[0.0], np.cumsum(kappa[:-1] * ds)])
        mid = heading + 0.5 * kappa * ds
        e = np.concatenate([[0.0], np.cumsum(np.sin(mid[:-1]) * ds)])
        n = np.concatenate([[0.0], np.cumsum(np.cos(mid[:-1]) * ds)])
        self.s, self.e, self.n, self.h = s, e, n, heading

    def at(self, s_m):
        s = np.asarray(s_m, float)
        return np.interp(s, self.s, self.e), np.interp(s, self.s, self.n), np.interp(s, self.s, self.h)


class SimulatedRun:
    """Everything a run produces, in arrival order (`events`), and the truth to score against."""

    def __init__(self, config: SimConfig) -> None:
        self.config = cfg = config
        self.rng = np.random.default_rng(cfg.seed)
        self.plane = LocalPlane(cfg.lat0_deg, cfg.lon0_deg)
        self.path = _Path(cfg.segments, cfg.route_heading_deg)
        self.channels = tuple(
            ChannelInfo(name=f'a{axle}_{side}_z', axle=axle, side=side, axis='vertical',
                        offset_from_gps_m=cfg.channel_offsets_m[axle - 1], range_mps2=cfg.clip_range_mps2)
            for axle in (1, 2) for side in ('left', 'right'))
        self._motion()
        self.crossings = self._register()
        self.truth = self._impacts()

    # ---- motion: antenna route distance p(t) on a 1 ms grid ----------------------------------
    def _motion(self) -> None:
        cfg = self.config
        end = cfg.end_s_m if cfg.end_s_m is not None else self.path.length_m - 20.0
        at = [cfg.start_s_m] + [s for s, _ in sorted(cfg.stops) if cfg.start_s_m < s < end] + [end]
        dwells = [0.0] + [d for s, d in sorted(cfg.stops) if cfg.start_s_m < s < end]
        legs = [(a, b, d) for a, b, d in zip(at[:-1], at[1:], dwells)]   # (from, to, dwell before)
        legs += [(end, cfg.start_s_m, cfg.stop_s)] if cfg.out_and_back else []
        dt = 1e-3
        t_all, p_all = [], []
        t_off = 0.0
        for a, b, dwell_s in legs:
            L = abs(b - a)
            v, acc = cfg.speed_mps, cfg.accel_mps2
            t_acc = v / acc
            d_acc = 0.5 * acc * t_acc ** 2
            if 2 * d_acc > L:
                t_acc = math.sqrt(L / acc)
                v, d_acc = acc * t_acc, L / 2
            t_cruise = (L - 2 * d_acc) / v
            T = 2 * t_acc + t_cruise
            t = np.arange(0.0, T, dt)
            x = np.where(t < t_acc, 0.5 * acc * t ** 2,
                         np.where(t < t_acc + t_cruise, d_acc + v * (t - t_acc),
                                  L - 0.5 * acc * np.maximum(T - t, 0.0) ** 2))
            p = a + np.sign(b - a) * x
            if dwell_s:
                dwell = np.arange(0.0, dwell_s, dt)
                t_all.append(t_off + dwell)
                p_all.append(np.full(dwell.size, a))
                t_off += dwell_s
            t_all.append(t_off + t)
            p_all.append(p)
            t_off += T
        self.t_s = np.concatenate(t_all)
        self.p_m = np.concatenate(p_all)
        self.travel_m = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(self.p_m)))])
        self.duration_s = float(self.t_s[-1])
        self.turn_s = float(self.t_s[np.argmax(self.p_m)]) if cfg.out_and_back else self.duration_s

    def antenna_s(self, t_s):
        return np.interp(t_s, self.t_s, self.p_m)

    def motion_sign(self, t_s: float) -> int:
        return 1 if t_s <= self.turn_s else -1

    # ---- register and truth ------------------------------------------------------------------
    def _register(self) -> tuple[Crossing, ...]:
        out = []
        for i, sc in enumerate(self.config.crossings):
            e, n, h = self.path.at(sc.s_m)
            heading = math.degrees(h) % 360.0 if sc.facing_along_route else (math.degrees(h) + 180.0) % 360.0
            # nose tip 0.75 m off the centreline towards its rail (seen along heading_deg)
            hh = math.radians(heading)
            left = np.array([-math.cos(hh), math.sin(hh)])
            off = 0.75 * (1 if sc.nose_side == 'left' else -1) * left
            lat, lon = self.plane.to_latlon(float(e) + off[0], float(n) + off[1])
            out.append(Crossing(id=f'X{i + 1:02d}', type=sc.type, lat_deg=float(lat), lon_deg=float(lon),
                                heading_deg=heading, nose_side=sc.nose_side, track='sim'))
        return tuple(out)

    def _impacts(self) -> list[TruthImpact]:
        cfg = self.config
        out = []
        for c, sc in zip(self.crossings, cfg.crossings):
            flip = {'left': 'right', 'right': 'left'}
            nose_coach_side = sc.nose_side if sc.facing_along_route else flip[sc.nose_side]
            for leg_sign in ((1, -1) if cfg.out_and_back else (1,)):
                facing = sc.facing_along_route == (leg_sign > 0)
                direction = 'facing' if facing else 'trailing'
                offsets = {ch.name: ch.offset_from_gps_m for ch in self.channels}
                lead = max(offsets.values()) if leg_sign > 0 else min(offsets.values())
                for ch in self.channels:
                    if ch.side != nose_coach_side:
                        continue
                    impact_s = sc.s_m + leg_sign * (cfg.impact_offset_m if facing else -cfg.impact_offset_m)
                    impact_s += self.rng.uniform(-cfg.impact_jitter_m, cfg.impact_jitter_m)
                    t = self._time_at(impact_s - ch.offset_from_gps_m, leg_sign)
                    if t is None:
                        continue
                    out.append(TruthImpact(c.id, direction, ch.name,
                                           'leading' if ch.offset_from_gps_m == lead else 'rear',
                                           T0_NS + int(round(t * 1e9)), impact_s))
        return sorted(out, key=lambda x: x.stamp_ns)

    def _time_at(self, antenna_s: float, leg_sign: int) -> float | None:
        leg = self.t_s <= self.turn_s if leg_sign > 0 else self.t_s > self.turn_s
        t, p = self.t_s[leg], self.p_m[leg]
        if p.size == 0 or not min(p) <= antenna_s <= max(p):
            return None
        if leg_sign < 0:
            t, p = t[::-1], p[::-1]
        return float(np.interp(antenna_s, p, t))

    def wheel_distance_past_nose(self, crossing_id: str, channel_name: str, stamp_ns: int) -> float:
        """True along-track distance of a channel's wheel past a nose tip (running direction)."""
        i = [c.id for c in self.crossings].index(crossing_id)
        t = (stamp_ns - T0_NS) * 1e-9
        off = next(ch.offset_from_gps_m for ch in self.channels if ch.name == channel_name)
        return float(self.motion_sign(t) * (self.antenna_s(t) + off - self.config.crossings[i].s_m))

    # ---- streams ------------------------------------------------------------------------------
    def tacho(self) -> list[tuple]:
        """(available_s, stamp_ns, distance_m, speed_mps, direction) at `tacho_hz`."""
        cfg = self.config
        circ_true = math.pi * cfg.wheel_diameter_m
        circ_told = circ_true * (1 + cfg.diameter_error)
        ta = np.arange(0.0, self.duration_s, 1.0 / cfg.tacho_hz)
        pulses = np.floor(np.interp(ta, self.t_s, self.travel_m) / circ_true * cfg.pulses_per_rev)
        t_edge = np.interp(pulses * circ_true / cfg.pulses_per_rev, self.travel_m, self.t_s)
        direction = np.where(ta <= self.turn_s, 1, -1)
        signed = np.cumsum(np.diff(pulses, prepend=0.0) * direction) * circ_told / cfg.pulses_per_rev
        speed = np.abs(np.interp(ta, self.t_s[1:], np.diff(self.p_m) / np.diff(self.t_s)))
        return [(float(a), T0_NS + int(round(te * 1e9)), float(d), float(v), int(k))
                for a, te, d, v, k in zip(ta, t_edge, signed, speed, direction)]

    def gps(self) -> tuple[list[tuple], list[tuple]]:
        """Fixes (available_s, stamp_ns, lat, lon, cov9) and velocities (available_s, stamp_ns, ve, vn)."""
        cfg = self.config
        rng = np.random.default_rng(cfg.seed + 2)       # every call gives the same run
        fixes, vels = [], []
        jumps = {}
        for t_j, size, count in cfg.jumps:
            k0 = int(round(t_j * cfg.gps_hz))
            ang = rng.uniform(0, 2 * math.pi)
            for k in range(count):
                jumps[k0 + k] = size * np.array([math.sin(ang), math.cos(ang)])
        cov = [cfg.gps_sigma_m ** 2, 0, 0, 0, cfg.gps_sigma_m ** 2, 0, 0, 0, (2 * cfg.gps_sigma_m) ** 2]
        a = math.exp(-1.0 / (cfg.gps_hz * cfg.gps_correlation_s)) if cfg.gps_correlation_s > 0 else 0.0
        error = rng.normal(0.0, cfg.gps_sigma_m, 2)
        for k, t in enumerate(np.arange(0.0, self.duration_s, 1.0 / cfg.gps_hz)):
            error = a * error + math.sqrt(1 - a * a) * rng.normal(0.0, cfg.gps_sigma_m, 2)
            if cfg.outage and cfg.outage[0] <= t < cfg.outage[0] + cfg.outage[1]:
                continue
            e, n, h = self.path.at(self.antenna_s(t))
            noise = error + jumps.get(k, 0.0)
            lat, lon = self.plane.to_latlon(float(e) + noise[0], float(n) + noise[1])
            stamp = T0_NS + int(round(t * 1e9))
            fixes.append((float(t + cfg.gps_latency_s), stamp, float(lat), float(lon), cov))
            dt = 0.05
            v = (self.antenna_s(t + dt) - self.antenna_s(t - dt)) / (2 * dt)
            ve, vn = v * math.sin(float(h)), v * math.cos(float(h))
            vn_noise = rng.normal(0.0, cfg.vel_sigma_mps, 2)
            vels.append((float(t + cfg.gps_latency_s), stamp, float(ve + vn_noise[0]), float(vn + vn_noise[1])))
        return fixes, vels

    def blocks(self) -> Iterator[tuple[float, Block]]:
        """(available_s, Block): ABA noise plus the impact bursts."""
        cfg = self.config
        n = cfg.block_samples
        fs = cfg.fs_hz
        names = [c.name for c in self.channels]
        rng = np.random.default_rng(cfg.seed + 1)
        impacts = [(ti.stamp_ns, names.index(ti.channel_name), ti.direction) for ti in self.truth]
        n_blocks = int(self.duration_s * fs / n)
        for seq in range(n_blocks):
            first = seq * n
            stamp = T0_NS + int(round(first * 1e9 / fs))
            data = rng.normal(0.0, cfg.noise_mps2, (len(names), n)).astype(np.float32)
            t = stamp + np.arange(n) * (1e9 / fs)
            for t_imp, ci, direction in impacts:
                if t_imp > t[-1] or t_imp + 0.1e9 < t[0]:
                    continue
                dt = (t - t_imp) * 1e-9
                on = dt >= 0
                gain = 1.0 if direction == 'facing' else 0.5          # thesis 4.3.2: facing is stronger
                for (f, amp, tau) in ((280.0, cfg.burst_mps2[0], cfg.burst_decay_s[0]),
                                      (550.0, cfg.burst_mps2[1], cfg.burst_decay_s[1])):
                    data[ci] += np.where(on, gain * amp * np.exp(-np.maximum(dt, 0) / tau)
                                         * np.sin(2 * math.pi * f * dt), 0.0).astype(np.float32)
            if seq in cfg.gaps:
                continue
            yield (first + n) / fs, Block(sequence=seq, first_sample_index=first, sample_rate_hz=fs,
                                          stamp_ns=stamp, channels=self.channels, data=data)

    def events(self) -> Iterator[tuple]:
        """All messages in arrival order: ('tacho', stamp, dist, speed, dir), ('fix', stamp, lat, lon,
        cov9), ('vel', stamp, ve, vn), ('block', Block)."""
        fixes, vels = self.gps()
        streams = [
            ((a, 0, ('tacho',) + tuple(rest)) for a, *rest in self.tacho()),
            ((a, 1, ('fix',) + tuple(rest)) for a, *rest in fixes),
            ((a, 2, ('vel',) + tuple(rest)) for a, *rest in vels),
            ((a, 3, ('block', b)) for a, b in self.blocks()),
        ]
        for _, _, ev in heapq.merge(*streams, key=lambda x: (x[0], x[1])):
            yield ev


def to_record(ev) -> LocalizerInput:
    """One event of `SimulatedRun.events` as a localizer input record (the simulator's fixes carry
    a known covariance)."""
    kind = ev[0]
    if kind == 'tacho':
        return TachoInput(int(ev[1]), float(ev[2]), int(ev[4]), float(ev[3]))
    if kind == 'fix':
        return FixInput(int(ev[1]), float(ev[2]), float(ev[3]), np.array(ev[4], dtype=float))
    if kind == 'vel':
        return VelocityInput(int(ev[1]), float(ev[2]), float(ev[3]))
    return ev[1]


def feed_one(localizer, ev) -> list:
    """One event of `SimulatedRun.events` into a `Localizer` core; returns the passages it released."""
    return localizer.feed(to_record(ev))


def feed(localizer, events) -> list:
    """Run events through a `Localizer` core; returns every passage (with the final flush)."""
    return localizer.feed_all(map(to_record, events)) + localizer.flush()


def two_way_route(n_crossings: int = 12, spacing_m: float = 350.0, seed: int = 3, **overrides) -> SimConfig:
    """A route with `n_crossings` crossings, alternating facing/trailing along the route, nose sides
    random, straights and gentle curves; run out and back."""
    rng = np.random.default_rng(seed)
    first = 250.0
    length = first + spacing_m * n_crossings + 150.0
    segments = []
    s = 0.0
    pieces = [(0.4, 0.0), (0.2, 1 / 1500), (0.2, 0.0), (0.2, -1 / 2000)]
    while s < length:
        for frac, k in pieces:
            L = frac * 1000.0
            segments.append((L, k))
            s += L
    crossings = [SimCrossing(s_m=first + i * spacing_m + rng.uniform(-30, 30), facing_along_route=bool(i % 2 == 0),
                             nose_side=str(rng.choice(['left', 'right']))) for i in range(n_crossings)]
    cfg: dict[str, Any] = dict(segments=tuple(segments), crossings=tuple(crossings), end_s_m=length - 30.0, seed=seed)
    cfg.update(overrides)
    return SimConfig(**cfg)


def to_message(event: tuple, pulses_per_rev: int = 200, wheel_diameter_m: float = 0.92):
    """(input kind, ROS message) of one `SimulatedRun.events` item, as the acquisition nodes publish them
    (built by `aba_acquisition.msg_conv`, like theirs)."""
    from aba_acquisition.msg_conv import (COVARIANCE_TYPE_DIAGONAL_KNOWN, block_to_msg, fix_to_msg, tacho_to_msg,
                                          velocity_to_msg)
    from aba_acquisition.tacho import TachoReading
    kind = event[0]
    if kind == 'block':
        return 'aba', block_to_msg(event[1])
    if kind == 'tacho':
        _, stamp, dist, speed, direction = event
        pulses = int(round(abs(dist) / (math.pi * wheel_diameter_m) * pulses_per_rev))
        return 'tacho', tacho_to_msg(TachoReading(stamp, pulses, dist, speed, direction), pulses_per_rev,
                                     wheel_diameter_m, frame_id='')
    if kind == 'fix':
        _, stamp, lat, lon, cov = event
        return 'fix', fix_to_msg(stamp, lat, lon, 0.0, cov, COVARIANCE_TYPE_DIAGONAL_KNOWN, frame_id='')
    if kind == 'vel':
        _, stamp, ve, vn = event
        return 'vel', velocity_to_msg(stamp, ve, vn, frame_id='')
    raise ValueError(f'unknown event {kind!r}')
