"""tacho_node: wheel-odometer pulses -> `tacho` (aba_msgs/Tacho): cumulative pulses, signed
distance, speed from pulse timing and direction (thesis 5.2.1: "the tachometer is used to
record train speed and ensure optimal positioning of the ABA signals").

Sources (`source` = simulated | gpiod | nidaqmx, see `tacho_sources`) are polled at
`publish_rate_hz`; the pulses go into a `tacho.Odometer`, whose reading is published each
period (the stamp is the time of the latest pulse; speed 0 after `standstill_timeout_s`).
"""
from __future__ import annotations

import sys

from aba_msgs.msg import Tacho
from rclpy.node import Node

from . import topics
from .diagnostics import ERROR, OK, WARN, Diagnostics, RateCounter
from .msg_conv import tacho_to_msg
from .node_runner import run_node
from .params import Param, declare_all, one_of, positive
from .qos import qos_of
from .tacho import (DIRECTION_FORWARD, DIRECTION_REVERSE, DIRECTION_UNKNOWN, Odometer, SpeedProfile,
                    distance_per_pulse_m)
from .tacho_sources import GpiodPulseSource, NidaqmxCounterSource, PulseSource, SimulatedPulseSource

DIRECTIONS = {'forward': DIRECTION_FORWARD, 'reverse': DIRECTION_REVERSE, 'unknown': DIRECTION_UNKNOWN}

PARAMS = [
    Param('source', 'simulated', 'pulse source: simulated | gpiod | nidaqmx',
          one_of('simulated', 'gpiod', 'nidaqmx'), 'one of simulated, gpiod, nidaqmx'),
    Param('pulses_per_revolution', 100, 'encoder pulses per wheel revolution', positive, '> 0'),
    Param('wheel_diameter_m', 0.92, 'wheel diameter [m]', positive, '> 0'),
    Param('direction', 'forward', 'single-phase sources: the direction reported (forward | reverse | '
          'unknown); two-phase sources measure it', one_of(*DIRECTIONS), 'forward, reverse or unknown'),
    Param('publish_rate_hz', 50.0, 'publishing (and polling) rate [Hz]', positive, '> 0'),
    Param('speed_window_s', 0.25, 'speed from the pulses of this window [s]', positive, '> 0'),
    Param('standstill_timeout_s', 2.0, 'no pulse for this long: speed 0 [s]', positive, '> 0'),
    Param('frame_id', 'tacho', 'header.frame_id'),
    Param('sim_profile_times_s', [0.0], 'simulated: speed profile times, from 0, increasing [s]'),
    Param('sim_profile_speeds_mps', [21.0], 'simulated: speed profile speeds [m/s]'),
    Param('sim_profile_loop', False, 'simulated: repeat the speed profile'),
    Param('gpio_chip', '/dev/gpiochip0', 'gpiod: GPIO chip device'),
    Param('gpio_line_a', 17, 'gpiod: line offset of phase A'),
    Param('gpio_line_b', -1, 'gpiod: line offset of phase B, -1 for a single-phase sensor'),
    Param('gpio_bias', 'pull_up', 'gpiod: pull_up | pull_down | disabled',
          one_of('pull_up', 'pull_down', 'disabled'), 'pull_up, pull_down or disabled'),
    Param('daq_counter', 'cDAQ1Mod3/ctr0', 'nidaqmx: counter channel'),
    Param('daq_two_phase', False, 'nidaqmx: quadrature encoder (A/B) instead of edge counting'),
]


def build_source(p: dict) -> PulseSource:
    direction = DIRECTIONS[p['direction']]
    if p['source'] == 'simulated':
        profile = SpeedProfile(p['sim_profile_times_s'], p['sim_profile_speeds_mps'], p['sim_profile_loop'])
        return SimulatedPulseSource(profile, distance_per_pulse_m(p['wheel_diameter_m'],
                                                                   p['pulses_per_revolution']), direction)
    if p['source'] == 'gpiod':
        if p['gpio_line_a'] < 0 or p['gpio_line_b'] == p['gpio_line_a']:
            raise ValueError("gpio_line_a must be >= 0 and differ from gpio_line_b")
        return GpiodPulseSource(p['gpio_chip'], p['gpio_line_a'], p['gpio_line_b'], p['gpio_bias'], direction)
    return NidaqmxCounterSource(p['daq_counter'], p['daq_two_phase'], p['pulses_per_revolution'], direction)


class TachoNode(Node):
    def __init__(self) -> None:
        super().__init__('tacho_node')
        self.p = declare_all(self, PARAMS)
        self.odometer = Odometer(self.p['pulses_per_revolution'], self.p['wheel_diameter_m'],
                                 speed_window_s=self.p['speed_window_s'],
                                 standstill_timeout_s=self.p['standstill_timeout_s'])
        self.source = build_source(self.p)
        self.pub = self.create_publisher(Tacho, topics.TACHO.name, qos_of(topics.TACHO))
        self.poll_errors = 0
        self._last_error = ''
        self._rate = RateCounter(self.p['publish_rate_hz'])
        diag = Diagnostics(self, hardware_id=f"tacho/{self.p['source']}")
        diag.add_task('rate', self._rate.take)
        diag.add_task('pulses', self._pulse_status)
        self.source.start()
        self.create_timer(1.0 / self.p['publish_rate_hz'], self._tick)
        self.get_logger().info(
            f"{self.p['source']} tachometer, {self.p['pulses_per_revolution']} pulses/rev, "
            f"wheel {self.p['wheel_diameter_m']} m, {'two' if self.source.two_phase else 'one'} phase(s)")

    def _tick(self) -> None:
        # the source has been looked at up to now: the low-speed bound must not count the time
        # this callback waited afterwards
        observed_ns = self.get_clock().now().nanoseconds
        try:
            for t_ns, direction in self.source.poll():
                self.odometer.add_pulse(t_ns, direction)
            self._last_error = ''
        except Exception as exc:   # a hardware hiccup must show up, not kill the node
            self.poll_errors += 1
            if str(exc) != self._last_error:
                self.get_logger().error(f'reading pulses failed: {exc}')
            self._last_error = str(exc)
        r = self.odometer.reading(observed_ns)
        self.pub.publish(tacho_to_msg(r, self.p['pulses_per_revolution'], self.p['wheel_diameter_m'],
                                      self.p['frame_id']))
        self._rate.tick()

    def _pulse_status(self):
        o = self.odometer
        values = {'pulses': o.pulses, 'distance_m': o.distance_m, 'out_of_order': o.out_of_order,
                  'poll_errors': self.poll_errors, 'two_phase': self.source.two_phase}
        if self.poll_errors:
            if self._last_error:
                return ERROR, f'reading pulses fails: {self._last_error}', values
            return WARN, f'{self.poll_errors} read errors earlier, reading now', values
        if o.out_of_order:
            return WARN, f'{o.out_of_order} pulses out of order ignored', values
        return OK, f'{o.pulses} pulses', values

    def destroy_node(self) -> None:
        self.source.close()
        super().destroy_node()


def main(argv=None) -> int:
    return run_node(TachoNode, argv)


if __name__ == '__main__':
    sys.exit(main())
