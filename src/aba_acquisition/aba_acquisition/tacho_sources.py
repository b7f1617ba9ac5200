"""Tachometer pulse sources behind one interface, ROS-free (thesis 5.2.1).

`poll()` returns the pulses since the previous call as (t_ns, direction) pairs, without
blocking; `two_phase` says whether the direction is measured (quadrature) or configured.

* `SimulatedPulseSource`: the pulses of a `SpeedProfile` (`tacho.SpeedProfile.pulse_times_s`);
* `GpiodPulseSource`: Linux GPIO edge events through the libgpiod v2 Python bindings
  (`gpiod.request_lines`, `LineSettings(edge_detection=..., bias=..., event_clock=REALTIME)`,
  `wait_edge_events`, `read_edge_events`; event `line_offset`, `event_type`, `timestamp_ns`),
  imported only when chosen; phase A alone (rising edges) or A and B (`QuadratureDecoder`);
* `NidaqmxCounterSource`: an NI-DAQmx counter input (`ci_channels.add_ci_count_edges_chan`, or
  `add_ci_ang_encoder_chan` with x1 decoding for two phases), read on demand with `read()`;
  the pulses counted since the last poll are spread evenly over the poll interval.
"""
from __future__ import annotations

import datetime as dt
import time

from .tacho import (DIRECTION_FORWARD, DIRECTION_REVERSE, DIRECTION_UNKNOWN, QuadratureDecoder,
                    SpeedProfile)

Pulses = list[tuple[int, int]]


class PulseSource:
    two_phase: bool = False

    def start(self) -> None:
        """Begin counting."""

    def poll(self) -> Pulses:
        raise NotImplementedError

    def close(self) -> None:
        """Release the hardware."""


class SimulatedPulseSource(PulseSource):
    def __init__(self, profile: SpeedProfile, distance_per_pulse_m: float,
                 direction: int = DIRECTION_UNKNOWN) -> None:
        self.profile = profile
        self.dpp = distance_per_pulse_m
        self.direction = direction
        self._t0_ns = 0
        self._t_s = 0.0
        self._count = 0

    def start(self) -> None:
        self._t0_ns = time.time_ns()

    def poll(self) -> Pulses:
        now_s = (time.time_ns() - self._t0_ns) / 1e9
        times = self.profile.pulse_times_s(self._t_s, now_s, self.dpp, self._count)
        self._t_s = now_s
        self._count += len(times)
        return [(self._t0_ns + int(round(t * 1e9)), self.direction) for t in times]


class GpiodPulseSource(PulseSource):
    def __init__(self, chip: str, line_a: int, line_b: int = -1, bias: str = 'pull_up',
                 direction: int = DIRECTION_UNKNOWN) -> None:
        import gpiod  # only when this source is chosen
        from gpiod.line import Bias, Clock, Edge, Value
        self.two_phase = line_b >= 0
        self.direction = direction
        self._lines = {line_a: 'A'} | ({line_b: 'B'} if self.two_phase else {})
        settings = gpiod.LineSettings(
            edge_detection=Edge.BOTH if self.two_phase else Edge.RISING,
            bias={'pull_up': Bias.PULL_UP, 'pull_down': Bias.PULL_DOWN, 'disabled': Bias.DISABLED}[bias],
            event_clock=Clock.REALTIME)
        self._rising = gpiod.EdgeEvent.Type.RISING_EDGE
        self._request = gpiod.request_lines(chip, consumer='aba_tacho',
                                            config={tuple(self._lines): settings})
        self._decoder = QuadratureDecoder()
        if self.two_phase:
            self._decoder.b_level = self._request.get_value(line_b) == Value.ACTIVE

    def poll(self) -> Pulses:
        pulses: Pulses = []
        while self._request.wait_edge_events(dt.timedelta(0)):
            for event in self._request.read_edge_events():
                rising = event.event_type == self._rising
                if not self.two_phase:
                    if rising:
                        pulses.append((int(event.timestamp_ns), self.direction))
                    continue
                direction = self._decoder.edge(self._lines[event.line_offset], rising)
                if direction is not None:
                    pulses.append((int(event.timestamp_ns), direction))
        return pulses

    def close(self) -> None:
        self._request.release()


class NidaqmxCounterSource(PulseSource):
    def __init__(self, counter: str, two_phase: bool, pulses_per_revolution: int,
                 direction: int = DIRECTION_UNKNOWN) -> None:
        import nidaqmx  # only when this source is chosen
        from nidaqmx.constants import AngleUnits, CountDirection, Edge, EncoderType
        self.two_phase = two_phase
        self.direction = direction
        self._task = nidaqmx.Task()
        try:
            if two_phase:
                self._task.ci_channels.add_ci_ang_encoder_chan(
                    counter, decoding_type=EncoderType.X_1, zidx_enable=False, units=AngleUnits.TICKS,
                    pulses_per_rev=int(pulses_per_revolution), initial_angle=0.0)
            else:
                self._task.ci_channels.add_ci_count_edges_chan(
                    counter, edge=Edge.RISING, initial_count=0, count_direction=CountDirection.COUNT_UP)
        except Exception:
            self._task.close()
            raise
        self._last_count = 0
        self._last_ns = 0

    def start(self) -> None:
        self._task.start()
        self._last_ns = time.time_ns()

    def poll(self) -> Pulses:
        count = int(round(float(self._task.read())))
        now_ns = time.time_ns()
        delta, self._last_count = count - self._last_count, count
        t0_ns, self._last_ns = self._last_ns, now_ns
        if delta == 0:
            return []
        direction = (DIRECTION_REVERSE if delta < 0 else DIRECTION_FORWARD) if self.two_phase else self.direction
        n = abs(delta)
        return [(t0_ns + (now_ns - t0_ns) * (k + 1) // n, direction) for k in range(n)]

    def close(self) -> None:
        self._task.close()
