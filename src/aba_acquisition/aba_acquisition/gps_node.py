"""gps_node: NMEA-0183 from a serial port (pyserial) -> `gps/fix` (NavSatFix), `gps/vel`
(TwistStamped), `gps/time_reference` (TimeReference); thesis 4.2.1: the roof GPS antenna
records the train position.

Decoding, counting of bad input and the covariance rules are in `nmea.NmeaDecoder`. This shell
follows nmea_navsat_driver's conventions: parameters `port`, `baud`, `frame_id`,
`time_ref_source`; the header stamp is the reception time (`stamp_source: receive`), or the
receiver's UTC (`stamp_source: gps`, when the date is known); the velocity is ENU
(linear.x east, linear.y north). The PC clock's offset from GPS time is on `/diagnostics`
("gps_node: clock", `clock_check`). A port that cannot be opened or fails while reading is
reopened with exponential back-off. A GGA without a fix is published with STATUS_NO_FIX and
NaN position, never swallowed.
"""
from __future__ import annotations

import math
import sys
import time

import serial
from geometry_msgs.msg import TwistStamped
from rclpy.node import Node
from sensor_msgs.msg import NavSatFix, TimeReference

from . import nmea, topics
from .clock_check import ClockCheck
from .diagnostics import ERROR, OK, STALE, WARN, Diagnostics, RateCounter
from .msg_conv import fix_to_msg, ns_to_stamp, velocity_to_msg
from .node_runner import run_node
from .params import Param, declare_all, one_of, positive
from .qos import qos_of

#: below this speed an empty course is read as "standing still", velocity (0, 0) [m/s]
STANDSTILL_SPEED_MPS = 0.2

PARAMS = [
    Param('port', '/dev/ttyUSB0', 'serial device of the receiver'),
    Param('baud', 4800, 'baud rate (NMEA-0183 default 4800)', positive, '> 0'),
    Param('frame_id', 'gps', 'header.frame_id (the antenna)'),
    Param('time_ref_source', 'gps', 'TimeReference.source'),
    Param('uere_m', nmea.DEFAULT_UERE_M,
          'user-equivalent range error for the HDOP covariance when no GST arrives [m]', positive, '> 0'),
    Param('stamp_source', 'receive', 'header stamps: receive (reception time) | gps (receiver UTC)',
          one_of('receive', 'gps'), 'receive or gps'),
    Param('reopen_backoff_initial_s', 0.5, 'first wait before reopening the port [s]', positive, '> 0'),
    Param('reopen_backoff_max_s', 10.0, 'longest wait between reopen attempts [s]', positive, '> 0'),
    Param('poll_period_s', 0.01, 'serial polling period [s]', positive, '> 0'),
    Param('fix_timeout_s', 3.0, 'no fix message for this long: diagnostics STALE [s]', positive, '> 0'),
    Param('expected_rate_hz', 1.0, 'expected fix rate for the rate diagnostic [Hz]', positive, '> 0'),
]


def _utc_ns(utc) -> int:
    return int(round(utc.timestamp() * 1e6)) * 1000


class GpsNode(Node):
    def __init__(self) -> None:
        super().__init__('gps_node')
        self.p = declare_all(self, PARAMS)
        self.decoder = nmea.NmeaDecoder(uere_m=self.p['uere_m'])
        self.fix_pub = self.create_publisher(NavSatFix, topics.GPS_FIX.name, qos_of(topics.GPS_FIX))
        self.vel_pub = self.create_publisher(TwistStamped, topics.GPS_VEL.name, qos_of(topics.GPS_VEL))
        self.time_pub = self.create_publisher(TimeReference, topics.GPS_TIME_REFERENCE.name,
                                              qos_of(topics.GPS_TIME_REFERENCE))
        self.serial: serial.Serial | None = None
        self._backoff_s = self.p['reopen_backoff_initial_s']
        self._next_open = 0.0
        self.opens = 0
        self.port_errors = 0
        self.bytes_read = 0
        self.fixes = 0
        self.no_fix = 0
        self.vel_without_course = 0
        self._last_fix: tuple[float, int] | None = None   # (monotonic time, status)
        self._last_port_error = ''
        self._rejected_seen = 0
        self._fix_rate = RateCounter(self.p['expected_rate_hz'], tolerance=0.5)
        self.clock_check = ClockCheck()
        diag = Diagnostics(self, hardware_id=f"gps:{self.p['port']}")
        diag.add_task('serial', self._serial_status)
        diag.add_task('nmea', self._nmea_status)
        diag.add_task('fix', self._fix_status)
        diag.add_task('rate', self._fix_rate.take)
        diag.add_task('clock', self.clock_check.status)
        self.create_timer(self.p['poll_period_s'], self._poll)
        self.get_logger().info(f"reading NMEA from {self.p['port']} at {self.p['baud']} Bd")

    # -- serial ---------------------------------------------------------------------------------
    def _open(self) -> None:
        try:
            self.serial = serial.Serial(self.p['port'], self.p['baud'], timeout=0)
        except (serial.SerialException, OSError, ValueError) as exc:
            self._port_failed(f'cannot open {self.p["port"]}: {exc}')
            return
        self.opens += 1
        self._backoff_s = self.p['reopen_backoff_initial_s']
        self.get_logger().info(f"opened {self.p['port']}")

    def _port_failed(self, why: str) -> None:
        self.port_errors += 1
        if why != self._last_port_error:
            self.get_logger().warn(f'{why}; retrying in {self._backoff_s:.3g} s')
        self._last_port_error = why
        if self.serial is not None:
            try:
                self.serial.close()
            except (serial.SerialException, OSError):
                pass
        self.serial = None
        self._next_open = time.monotonic() + self._backoff_s
        self._backoff_s = min(2 * self._backoff_s, self.p['reopen_backoff_max_s'])

    def _poll(self) -> None:
        if self.serial is None:
            if time.monotonic() >= self._next_open:
                self._open()
            return
        try:
            data = self.serial.read(max(1, self.serial.in_waiting))
        except (serial.SerialException, OSError) as exc:
            self._port_failed(f'reading {self.p["port"]} failed: {exc}')
            return
        if not data:
            return
        self._last_port_error = ''
        self.bytes_read += len(data)
        receive_ns = self.get_clock().now().nanoseconds
        for event in self.decoder.feed(data):
            self._publish(event, receive_ns)

    # -- messages -------------------------------------------------------------------------------
    def _stamp_ns(self, utc, receive_ns: int) -> int:
        if self.p['stamp_source'] == 'gps' and utc is not None:
            return _utc_ns(utc)
        return receive_ns

    def _publish(self, event, receive_ns: int) -> None:
        if isinstance(event, nmea.GpsFix):
            self.fix_pub.publish(self.fix_msg(event, receive_ns))
            self.fixes += 1
            self.no_fix += int(event.status == nmea.STATUS_NO_FIX)
            self._last_fix = (time.monotonic(), event.status)
            self._fix_rate.tick()
        elif isinstance(event, nmea.GpsVelocity):
            self.vel_pub.publish(self.vel_msg(event, receive_ns))
        elif isinstance(event, nmea.GpsTime):
            msg = TimeReference()
            msg.header.stamp = ns_to_stamp(receive_ns)
            msg.header.frame_id = self.p['frame_id']
            msg.time_ref = ns_to_stamp(_utc_ns(event.utc))
            self.clock_check.add(receive_ns, _utc_ns(event.utc))
            msg.source = self.p['time_ref_source']
            self.time_pub.publish(msg)

    def fix_msg(self, fix: nmea.GpsFix, receive_ns: int) -> NavSatFix:
        return fix_to_msg(self._stamp_ns(fix.utc, receive_ns), fix.latitude_deg, fix.longitude_deg, fix.altitude_m,
                          fix.covariance_enu_m2, fix.covariance_type, fix.status, fix.service, self.p['frame_id'])

    def vel_msg(self, vel: nmea.GpsVelocity, receive_ns: int) -> TwistStamped:
        east = north = 0.0
        if math.isfinite(vel.course_deg):
            course = math.radians(vel.course_deg)
            east, north = vel.speed_mps * math.sin(course), vel.speed_mps * math.cos(course)
        elif vel.speed_mps >= STANDSTILL_SPEED_MPS:
            self.vel_without_course += 1
            east = north = math.nan
        return velocity_to_msg(receive_ns, east, north, self.p['frame_id'])

    # -- diagnostics ----------------------------------------------------------------------------
    def _serial_status(self):
        values = {'port': self.p['port'], 'open': self.serial is not None, 'opens': self.opens,
                  'port_errors': self.port_errors, 'bytes_read': self.bytes_read}
        if self.serial is None:
            return ERROR, f'port closed: {self._last_port_error or "not opened yet"}', values
        return OK, 'port open', values

    def _nmea_status(self):
        stats = self.decoder.stats
        values = stats.as_dict()
        values['vel_without_course'] = self.vel_without_course
        rejected = stats.rejected + stats.parse_error + values['invalid']
        new, self._rejected_seen = rejected - self._rejected_seen, rejected
        if new:
            reasons = ', '.join(f'{k} {v}' for k, v in sorted(stats.invalid.items()))
            return WARN, (f'{new} bad lines or impossible values in the last period ({rejected} in total'
                          + (f'; impossible: {reasons}' if reasons else '') + ')'), values
        return OK, f'{stats.valid} valid sentences, {rejected} rejected in total', values

    def _fix_status(self):
        values = {'fixes': self.fixes, 'no_fix': self.no_fix}
        if self._last_fix is None:
            return STALE, 'no fix message yet', values
        age = time.monotonic() - self._last_fix[0]
        values['age_s'] = age
        if age > self.p['fix_timeout_s']:
            return STALE, f'no fix message for {age:.1f} s', values
        if self._last_fix[1] == nmea.STATUS_NO_FIX:
            return WARN, 'receiver has no fix', values
        return OK, 'fix', values

    def destroy_node(self) -> None:
        if self.serial is not None:
            self.serial.close()
        super().destroy_node()


def main(argv=None) -> int:
    return run_node(GpsNode, argv)


if __name__ == '__main__':
    sys.exit(main())
