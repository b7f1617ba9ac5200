"""`aba-status`: the operator's live page on http://127.0.0.1:8080/ (parameters `bind`, `port`).

Thin ROS shell: `/diagnostics_agg` (from aba-aggregator), `gps/fix`, `crossings/assessment` and
`crossings/health` are translated into `status_model.StatusModel`; `web.StatusServer` (aiohttp, its own thread)
serves the page and `/api/status` from the model's snapshots.
"""
from __future__ import annotations

import sys
import time

from aba_msgs.msg import CrossingAssessment, CrossingHealth
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from sensor_msgs.msg import NavSatFix

from aba_acquisition import topics
from aba_acquisition.diagnostics import level_of
from aba_acquisition.msg_conv import stamp_to_ns
from aba_acquisition.node_runner import run_node
from aba_acquisition.params import Param, declare_all, positive
from aba_acquisition.qos import SENSOR_QOS, qos_of
from crossing_detector.passage import DIRECTIONS, WHEELS

from .status_model import StatusModel, assessment_dict, crossing_dict, horizontal_sigma_m
from .web import StatusServer, check_bind

PARAMS = (
    Param('bind', '127.0.0.1', 'address to serve the page on (an IP address; 0.0.0.0 = every interface)',
          check_bind, 'an IPv4 or IPv6 address'),
    Param('port', 8080, 'TCP port of the page (0: any free port, printed)', lambda v: 0 <= v <= 65535,
          '0..65535'),
    Param('run_id', '', 'run id shown; "" = the recorder\'s, else that of the assessments'),
    Param('max_assessments', 50, 'assessments kept on the page (newest first)', positive, '> 0'),
    Param('disk_path', '', 'where free disk space is measured; "" = the recorder\'s bag path'),
    Param('stale_timeout_s', 5.0, 'no /diagnostics_agg for this long: coach STALE [s]',
          positive, '> 0'),
    Param('gps_timeout_s', 3.0, 'no gps/fix for this long: GPS STALE [s]', positive, '> 0'),
)


class StatusNode(Node):
    def __init__(self) -> None:
        super().__init__('aba_status')
        p = declare_all(self, PARAMS)
        self.model = StatusModel(p['run_id'], p['max_assessments'], p['disk_path'], p['stale_timeout_s'],
                                 p['gps_timeout_s'])
        self.create_subscription(DiagnosticArray, topics.DIAGNOSTICS_AGG.name, self._on_agg,
                                 qos_of(topics.DIAGNOSTICS_AGG))
        self.create_subscription(NavSatFix, topics.GPS_FIX.name, self._on_fix, SENSOR_QOS)   # a monitor: loss is fine
        self.create_subscription(CrossingAssessment, topics.ASSESSMENT.name, self._on_assessment,
                                 qos_of(topics.ASSESSMENT))
        self.create_subscription(CrossingHealth, topics.CROSSING_HEALTH.name, self._on_crossing,
                                 qos_of(topics.CROSSING_HEALTH))
        self.server = StatusServer(lambda: self.model.snapshot(time.monotonic()), p['bind'], p['port'])
        self.server.start()
        # printed, not only logged: the operator (and make demo) read the address here
        print(f'aba-status: serving {self.server.url}', flush=True)

    def _on_agg(self, msg: DiagnosticArray) -> None:
        self.model.set_rollup([{'name': s.name, 'level': level_of(s.level), 'message': s.message,
                                'values': {kv.key: kv.value for kv in s.values}} for s in msg.status],
                              time.monotonic())

    def _on_fix(self, msg: NavSatFix) -> None:
        stamp_ns = stamp_to_ns(msg.header.stamp)
        self.model.set_fix(msg.status.status, msg.latitude, msg.longitude, msg.altitude,
                           horizontal_sigma_m(msg.position_covariance, msg.position_covariance_type), stamp_ns,
                           time.monotonic())

    def _on_assessment(self, m: CrossingAssessment) -> None:
        stamp_ns = stamp_to_ns(m.header.stamp)
        self.model.add_assessment(assessment_dict(
            m.run_id, m.crossing_id, stamp_ns, DIRECTIONS[m.direction] if m.direction < len(DIRECTIONS) else '?',
            WHEELS[m.wheel] if m.wheel < len(WHEELS) else '?', m.channel_name, m.speed_mps, m.assessed,
            m.level, m.message))

    def _on_crossing(self, m: CrossingHealth) -> None:
        stamp_ns = stamp_to_ns(m.header.stamp)
        self.model.add_crossing(crossing_dict(
            m.run_id, m.crossing_id, stamp_ns, DIRECTIONS[m.direction] if m.direction < len(DIRECTIONS) else '?',
            m.verdict, m.confidence, m.passages, m.wheels, m.level, m.message))

    def destroy_node(self) -> None:
        self.server.stop()
        super().destroy_node()


def main(argv: list[str] | None = None) -> int:
    return run_node(StatusNode, sys.argv if argv is None else argv, name='aba-status')


if __name__ == '__main__':
    sys.exit(main())
