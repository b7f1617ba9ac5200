"""Tachometer (wheel odometer) core, ROS-free: pulses -> distance, speed, direction.

Thesis 5.2.1: "the tachometer is used to record train speed and ensure optimal positioning of
the ABA signals". A pulse generator on an axle gives `pulses_per_revolution` pulses per wheel
revolution, so one pulse is pi * wheel_diameter_m / pulses_per_revolution of rolling distance.

* `Odometer` accumulates pulse events (time, direction) into cumulative pulses, signed
  distance and a speed from pulse timing: the pulses of the last `speed_window_s` before the
  latest pulse, at least two. At low speed the estimate is bounded by the time since the last
  pulse (no new pulse for dt means the speed is at most one pulse distance / dt), and after
  `standstill_timeout_s` without a pulse the speed is 0.
* `QuadratureDecoder` turns edges of two phases A/B (90 degrees apart) into counted pulses with
  direction (x1 decoding: one pulse per rising edge of A; B high then means reverse).
* `SpeedProfile` and `pulse_times_s` give the pulse times of a distance(t) profile; the
  simulated source and the simulation bridge use them to produce consistent tacho data.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass
from typing import Sequence

import numpy as np

DIRECTION_UNKNOWN, DIRECTION_FORWARD, DIRECTION_REVERSE = 0, 1, -1


def distance_per_pulse_m(wheel_diameter_m: float, pulses_per_revolution: int) -> float:
    """Rolling distance of one pulse [m]."""
    if not wheel_diameter_m > 0:
        raise ValueError(f'wheel_diameter_m must be > 0, got {wheel_diameter_m}')
    if pulses_per_revolution < 1:
        raise ValueError(f'pulses_per_revolution must be >= 1, got {pulses_per_revolution}')
    return math.pi * wheel_diameter_m / pulses_per_revolution


@dataclass(frozen=True)
class TachoReading:
    """The content of an aba_msgs/Tacho message."""

    stamp_ns: int            # time of the latest pulse counted (0 before the first)
    pulses: int              # cumulative, both directions
    distance_m: float        # signed
    speed_mps: float         # >= 0
    direction: int           # DIRECTION_*


class Odometer:
    """Accumulates pulse events; memory bounded by `max_window_pulses`."""

    def __init__(self, pulses_per_revolution: int, wheel_diameter_m: float, *,
                 speed_window_s: float = 0.25, standstill_timeout_s: float = 2.0,
                 max_window_pulses: int = 4096) -> None:
        self.distance_per_pulse_m = distance_per_pulse_m(wheel_diameter_m, pulses_per_revolution)
        if not speed_window_s > 0:
            raise ValueError(f'speed_window_s must be > 0, got {speed_window_s}')
        if not standstill_timeout_s > 0:
            raise ValueError(f'standstill_timeout_s must be > 0, got {standstill_timeout_s}')
        self.pulses_per_revolution = int(pulses_per_revolution)
        self.wheel_diameter_m = float(wheel_diameter_m)
        self._window_ns = int(speed_window_s * 1e9)
        self._timeout_ns = int(standstill_timeout_s * 1e9)
        self._times: deque[int] = deque(maxlen=max(2, max_window_pulses))
        self.pulses = 0
        self._signed_pulses = 0
        self.direction = DIRECTION_UNKNOWN
        self.last_pulse_ns = 0
        self.out_of_order = 0        # pulses older than the latest one, counted and ignored

    def add_pulse(self, t_ns: int, direction: int = DIRECTION_UNKNOWN) -> None:
        """One pulse at `t_ns`; direction DIRECTION_UNKNOWN counts as forward for distance."""
        if self.pulses and t_ns < self.last_pulse_ns:
            self.out_of_order += 1
            return
        if direction != self.direction:
            self._times.clear()      # a reversal: the speed restarts from the new pulses
            self.direction = direction
        self.pulses += 1
        self._signed_pulses += -1 if direction == DIRECTION_REVERSE else 1
        self.last_pulse_ns = int(t_ns)
        self._times.append(int(t_ns))
        while self._times and self._times[0] < t_ns - self._window_ns and len(self._times) > 2:
            self._times.popleft()

    def add_pulses(self, times_ns: Sequence[int], direction: int = DIRECTION_UNKNOWN) -> None:
        for t in times_ns:
            self.add_pulse(int(t), direction)

    @property
    def distance_m(self) -> float:
        return self._signed_pulses * self.distance_per_pulse_m

    def speed_mps(self, now_ns: int) -> float:
        """Speed from pulse timing, bounded by the time since the last pulse (see module doc)."""
        if len(self._times) < 2:
            return 0.0
        since_ns = now_ns - self.last_pulse_ns
        if since_ns > self._timeout_ns:
            return 0.0
        span_ns = self._times[-1] - self._times[0]
        speed = (len(self._times) - 1) * self.distance_per_pulse_m / (span_ns * 1e-9) if span_ns > 0 else 0.0
        if since_ns > 0:
            speed = min(speed, self.distance_per_pulse_m / (since_ns * 1e-9))
        return speed

    def reading(self, now_ns: int) -> TachoReading:
        return TachoReading(stamp_ns=self.last_pulse_ns, pulses=self.pulses, distance_m=self.distance_m,
                            speed_mps=self.speed_mps(now_ns), direction=self.direction)


class QuadratureDecoder:
    """x1 decoding of two-phase edges: a pulse per rising edge of A, reverse when B is high.

    Phase B leads A by 90 degrees when the train runs backwards (the wiring convention; swap
    the lines to invert it)."""

    def __init__(self, b_level: bool = False) -> None:
        self.b_level = bool(b_level)

    def edge(self, line: str, rising: bool) -> int | None:
        """Feed one edge of line 'A' or 'B'; returns the pulse direction for a counted pulse."""
        if line == 'B':
            self.b_level = bool(rising)
            return None
        if line != 'A':
            raise ValueError(f"line must be 'A' or 'B', got {line!r}")
        if not rising:
            return None
        return DIRECTION_REVERSE if self.b_level else DIRECTION_FORWARD


def pulse_times_s(t_s: np.ndarray, distance_m: np.ndarray, distance_per_pulse_m: float,
                  start_pulse: int = 0) -> np.ndarray:
    """Times at which a non-decreasing travelled distance(t) (sampled, interpolated linearly)
    reaches (k + 1) * distance_per_pulse_m for k >= start_pulse: pulse k fires at that time.

    Returns the times of pulses start_pulse, start_pulse + 1, ... up to t_s[-1]."""
    t_s, distance_m = np.asarray(t_s, float), np.asarray(distance_m, float)
    if t_s.shape != distance_m.shape or t_s.ndim != 1:
        raise ValueError('t_s and distance_m must be 1-D arrays of the same length')
    if np.any(np.diff(distance_m) < 0):
        raise ValueError('distance_m must be non-decreasing (travelled distance)')
    if t_s.size == 0:
        return np.zeros(0)
    last = int(math.floor(distance_m[-1] / distance_per_pulse_m + 1e-12))
    targets = np.arange(start_pulse + 1, last + 1) * distance_per_pulse_m
    targets = targets[targets >= distance_m[0]]
    # np.interp needs strictly increasing xp: drop stand-still repeats (keep the first)
    keep = np.concatenate([[True], np.diff(distance_m) > 0])
    return np.interp(targets, distance_m[keep], t_s[keep])


class SpeedProfile:
    """Piecewise-linear speed(t) >= 0 through (times_s, speeds_mps), held after the last point
    or repeated when `loop`; distance(t) is its exact integral."""

    def __init__(self, times_s: Sequence[float], speeds_mps: Sequence[float], loop: bool = False) -> None:
        self.t = np.asarray(times_s, float)
        self.v = np.asarray(speeds_mps, float)
        if self.t.ndim != 1 or self.t.shape != self.v.shape or self.t.size < 1:
            raise ValueError('profile times and speeds must be equal-length, non-empty lists')
        if self.t[0] != 0.0 or np.any(np.diff(self.t) <= 0):
            raise ValueError('profile times must start at 0 and increase strictly')
        if np.any(self.v < 0) or not np.all(np.isfinite(self.v)):
            raise ValueError('profile speeds must be finite and >= 0 (direction is separate)')
        if loop and self.t.size < 2:
            raise ValueError('a looped profile needs at least two points')
        self.loop = loop
        seg = np.diff(self.t) * (self.v[:-1] + self.v[1:]) / 2.0
        self._cum = np.concatenate([[0.0], np.cumsum(seg)])
        self._slope = np.concatenate([np.diff(self.v) / np.diff(self.t), [0.0]])

    @property
    def period_s(self) -> float:
        return float(self.t[-1])

    def speed(self, t_s: np.ndarray | float) -> np.ndarray:
        t = self._wrap(np.asarray(t_s, float))
        return np.interp(t, self.t, self.v)

    def _wrap(self, t: np.ndarray) -> np.ndarray:
        return np.mod(t, self.period_s) if self.loop else t

    def distance(self, t_s: np.ndarray | float) -> np.ndarray:
        """Travelled distance since t = 0 [m]."""
        t = np.asarray(t_s, float)
        laps = np.floor(t / self.period_s) if self.loop else np.zeros_like(t)
        tw = t - laps * self.period_s
        i = np.clip(np.searchsorted(self.t, tw, side='right') - 1, 0, self.t.size - 1)
        dt = tw - self.t[i]
        return laps * self._cum[-1] + self._cum[i] + self.v[i] * dt + 0.5 * self._slope[i] * dt ** 2

    def pulse_times_s(self, t0_s: float, t1_s: float, distance_per_pulse_m: float,
                      start_pulse: int, step_s: float = 1e-3) -> np.ndarray:
        """Times in [t0_s, t1_s] of pulses start_pulse, start_pulse + 1, ... (`pulse_times_s`);
        with start_pulse = the pulses emitted up to t0_s, successive calls never repeat one."""
        n = max(2, int(math.ceil((t1_s - t0_s) / step_s)) + 1)
        t = np.linspace(t0_s, t1_s, n)
        return pulse_times_s(t, self.distance(t), distance_per_pulse_m, start_pulse)
