"""`localizer_node`: GPS + tachometer + ABA blocks -> aligned `crossings/passage` (thesis 5.2.1).

A thin shell over `localizer.Localizer`: subscribes ``aba/raw``, ``tacho``, ``gps/fix`` and
``gps/vel`` (LOSSLESS_QOS: keep-all, back-pressure instead of an overwrite), publishes
``crossings/passage`` (EVENT_QOS) and its health on
``/diagnostics`` (fix state, outage length, position sigma, odometer scale, passages found).

    localizer_node --ros-args -p register_path:=crossings.csv [--params-file localizer.yaml]
"""
from __future__ import annotations

import dataclasses
import sys

from aba_msgs.msg import AbaBlock, CrossingPassage, Tacho
from geometry_msgs.msg import TwistStamped
from rclpy.duration import Duration
from rclpy.node import Node
from sensor_msgs.msg import NavSatFix

from aba_acquisition.held_publisher import HeldPublisher
from aba_acquisition.node_runner import run_node
from aba_acquisition.diagnostics import ERROR, OK, STALE, WARN, Diagnostics
from aba_acquisition.params import Param, declare_all, field_comments, non_negative, positive
from aba_acquisition import topics
from aba_acquisition.qos import lossless_qos_of, qos_of

from .fusion import FusionConfig
from .localizer import INPUT_KINDS, Localizer, LocalizerConfig
from .localizer_input import INPUT_TOPICS, NODE_ONLY_PARAMS, handle
from .passage_conv import passage_to_msg
from .register import load_register

FLUSH_ACK_TIMEOUT_S = 5.0   # on stop: how long to wait for the subscribers to take the last passages
_MSG_TYPES = {'aba': AbaBlock, 'tacho': Tacho, 'fix': NavSatFix, 'vel': TwistStamped}


def _config_params() -> list[Param]:
    """One ROS parameter per LocalizerConfig / FusionConfig field (``fusion.<name>``), typed by its
    default; the dataclasses validate the values."""
    out = []
    for cls, prefix in ((LocalizerConfig, ''), (FusionConfig, 'fusion.')):
        defaults = cls()
        comments = field_comments(cls)
        for f in dataclasses.fields(cls):
            if f.name == 'fusion':
                continue
            value = getattr(defaults, f.name)
            out.append(Param(prefix + f.name, value, comments.get(f.name, f'{cls.__name__}.{f.name}')))
    return out


PARAMS = [
    Param('register_path', '', 'crossing register file (.csv or .geojson)', lambda v: bool(v.strip()),
          'a register file path is required'),
    Param('outage_warn_s', 5.0, 'GPS outage length reported as WARN [s]', positive, '> 0'),
    Param('wait_for_subscribers', 0, 'hold the passages until this many subscriptions matched (detector, '
          'recorder); 0 = publish at once', non_negative, '>= 0'),
    Param('wait_timeout_s', 30.0, 'then publish anyway [s]', positive, '> 0'),
] + _config_params()


class LocalizerNode(Node):
    def __init__(self) -> None:
        super().__init__('localizer_node')
        self.p = declare_all(self, PARAMS)
        self.register = load_register(self.p['register_path'])
        for w in self.register.warnings:
            self.get_logger().warn(w)
        config = LocalizerConfig.from_mapping(
            {k: v for k, v in self.p.items() if k not in NODE_ONLY_PARAMS})
        self.core = Localizer(self.register, config)
        self.pub = HeldPublisher(self, CrossingPassage, topics.PASSAGE.name, qos_of(topics.PASSAGE),
                                 self.p['wait_for_subscribers'], self.p['wait_timeout_s'])
        for kind, topic in INPUT_TOPICS.items():   # must not lose a message: the lossless profile
            self.create_subscription(_MSG_TYPES[kind], topic.name, self._callback(kind), lossless_qos_of(topic))
        diag = Diagnostics(self, hardware_id='localizer')
        diag.add_task('position', self._position_status)
        diag.add_task('passages', self._passage_status)
        diag.add_task('register', self._register_status)
        self.get_logger().info(f'{len(self.register)} crossings from {self.register.source} '
                               f'({len(self.register.warnings)} rows skipped)')

    def _callback(self, kind: str):
        def cb(msg) -> None:
            self._publish(handle(self.core, kind, msg))
        return cb

    def _publish(self, passages) -> None:
        for p in passages:
            self.pub.publish(passage_to_msg(p))
            text = (f'passage {p.crossing_id} {p.direction} {p.wheel} {p.channel_name} '
                    f'{p.speed_mps:.1f} m/s sigma {p.position_sigma_m:.2f} m shift '
                    f'{p.alignment_shift_m:+.2f} m')
            # rclpy refuses one call site logging at two severities: two call sites
            if p.complete:
                self.get_logger().info(text)
            else:
                self.get_logger().warn(f'{text} incomplete: {",".join(p.flags)}')

    def finish(self) -> None:
        """On SIGINT/SIGTERM (`run_node`): the inputs still in the stamp-order queue and the
        passages waiting for ABA are processed and published (flagged `truncated` where their
        data never came), and delivery is awaited, so stopping the node loses no passage."""
        passages = self.core.flush()
        self._publish(passages)
        self.pub.release('stopping' if self.pub.held else '')
        if passages:
            self.get_logger().info(f'stopping: {len(passages)} passages flushed')
            self.pub.publisher.wait_for_all_acked(Duration(seconds=FLUSH_ACK_TIMEOUT_S))

    # ---- diagnostics --------------------------------------------------------------------------
    def _position_status(self):
        s = self.core.status()
        values = {k: s[k] for k in ('initialized', 'outage_s', 'position_sigma_m', 'odometer_scale',
                                    'odometer_source', 'fixes_accepted', 'fixes_rejected', 'fixes_no_fix',
                                    'filter_resets', 'heading_resets', 'gps_jumps', 'position_trusted')}
        values['odometer_samples'] = len(self.core.filter.history)
        if not values['odometer_samples'] and s['fixes_accepted'] + s['fixes_no_fix']:
            return ERROR, 'no tachometer and no GPS speed: cannot position the ABA', values
        if s['odometer_source'] == 'gps':
            return WARN, f"no tachometer: GPS-only position, sigma {s['position_sigma_m']:.2f} m", values
        if not s['initialized']:
            return STALE, 'waiting for a GPS fix and heading', values
        if s['outage_s'] > self.p['outage_warn_s']:
            return WARN, f"GPS outage {s['outage_s']:.0f} s: odometer only, sigma " \
                         f"{s['position_sigma_m']:.2f} m", values
        if not s['position_trusted']:
            return WARN, 'GPS contradicts the position (a jump, or just re-initialised): passages ' \
                         'flagged position_uncertain', values
        if s['position_sigma_m'] > self.core.config.position_sigma_limit_m:
            return WARN, f"position sigma {s['position_sigma_m']:.2f} m above the limit", values
        return OK, f"fix ok, sigma {s['position_sigma_m']:.2f} m", values

    def _passage_status(self):
        s = self.core.status()
        values = {k: s[k] for k in ('passages', 'incomplete_passages', 'passed_without_aba',
                                    'passed_without_nose_channel', 'passed_before_fix', 'passed_retraced',
                                    'pending', 'aba_gaps',
                                    'aba_standstill_dropped_s',
                                    'impact_feedback_updates', *(f'inputs_{k}' for k in INPUT_KINDS))}
        last = self.core.last_passage
        if last is not None:
            values['last'] = f'{last.crossing_id} {last.direction} {last.wheel} {",".join(last.flags) or "complete"}'
        if s['passed_without_aba']:
            return ERROR, f"{s['passed_without_aba']} crossings passed without ABA channels", values
        if last is not None and not last.complete:
            return WARN, f"{s['passages']} passages, last incomplete ({','.join(last.flags)})", values
        before = f", {s['passed_before_fix']} crossings passed before the first fix" if s['passed_before_fix'] else ''
        return OK, f"{s['passages']} passages ({s['incomplete_passages']} incomplete{before})", values

    def _register_status(self):
        values = {'crossings': len(self.register), 'skipped_rows': len(self.register.warnings),
                  'source': self.register.source}
        if self.register.warnings:
            return WARN, f'{len(self.register.warnings)} register rows skipped', values
        return OK, f'{len(self.register)} crossings', values


def main(args=None) -> int:
    return run_node(LocalizerNode, args)


if __name__ == '__main__':
    sys.exit(main())
