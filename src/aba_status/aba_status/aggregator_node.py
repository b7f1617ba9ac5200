"""`aba-aggregator`: every node's `/diagnostics` and the silence of the sensor topics rolled up
into one `coach` status on `/diagnostics_agg` (diagnostic_msgs/DiagnosticArray), after
diagnostic_aggregator (not on PyPI). The rollup is `rollup.Rollup`; this node only subscribes
and publishes.

Published every `publish_period_s`: `/coach` (the worst of everything, values: each node and
topic's level), `/coach/<node>` (the worst of its tasks), `/coach/<node>/<task>` (the task's
latest status with its own values, `age_s` added) and `/coach/topics/<topic>`.
"""
from __future__ import annotations

import sys
import time

from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node

from aba_acquisition import bag, topics
from aba_acquisition.diagnostics import level_of, make_status
from aba_acquisition.msg_conv import message_type_class
from aba_acquisition.node_runner import run_node
from aba_acquisition.params import Param, declare_all, positive
from aba_acquisition.qos import SENSOR_QOS, qos_of

from .ros_params import declare_string_list
from .rollup import COACH_NAME, DEFAULT_STALE_TIMEOUT_S, TOPICS_PREFIX, Item, Rollup

PARAMS = (
    Param('stale_timeout_s', DEFAULT_STALE_TIMEOUT_S,
          'a task not repeated for this long is STALE (diagnostic_aggregator timeout) [s]', positive, '> 0'),
    Param('publish_period_s', 1.0, 'period of /diagnostics_agg [s]', positive, '> 0'),
    Param('topics', [t.name for t in (topics.ABA_RAW, topics.GPS_FIX, topics.TACHO)],
          'sensor topics watched for silence'),
    Param('topic_timeouts_s', [1.0, 3.0, 1.0],
          'per topic: silent for longer than this = STALE [s] (aba/raw: 50 ms blocks, gps/fix: 1 Hz, tacho: 50 Hz)'),
)


class AggregatorNode(Node):
    def __init__(self) -> None:
        super().__init__('aba_aggregator')
        p = declare_all(self, PARAMS)
        expected = declare_string_list(self, 'expected_nodes', 'nodes that must report: STALE until they do')
        if len(p['topics']) != len(p['topic_timeouts_s']):
            raise ValueError(f"parameter 'topic_timeouts_s' has {len(p['topic_timeouts_s'])} entries, "
                             f"'topics' {len(p['topics'])}: one timeout per topic")
        watched = [bag.normalize_topic(self.resolve_topic_name(t)) for t in p['topics']]
        self.rollup = Rollup(p['stale_timeout_s'], dict(zip(watched, p['topic_timeouts_s'])), expected)
        self._pub = self.create_publisher(DiagnosticArray, topics.DIAGNOSTICS_AGG.name, qos_of(topics.DIAGNOSTICS_AGG))
        self.create_subscription(DiagnosticArray, topics.DIAGNOSTICS.name, self._on_diagnostics,
                                 qos_of(topics.DIAGNOSTICS))
        self._subs: dict[str, object] = {}
        self._pending = list(watched)
        self._subscribe_topics()
        if self._pending:
            self._discovery = self.create_timer(1.0, self._subscribe_topics)
        self.create_timer(p['publish_period_s'], self._publish)

    def _subscribe_topics(self) -> None:
        """Raw (undecoded) best-effort subscriptions: only the arrival time matters here."""
        discovered = dict(self.get_topic_names_and_types())
        for topic in list(self._pending):
            msgtype = topics.msgtype_of(topic, discovered)
            if msgtype is None:
                continue
            self._subs[topic] = self.create_subscription(
                message_type_class(msgtype), topic, lambda _cdr, t=topic: self.rollup.topic_seen(t, time.monotonic()),
                SENSOR_QOS, raw=True)
            self._pending.remove(topic)
        if not self._pending and hasattr(self, '_discovery'):
            self._discovery.cancel()

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        now_s = time.monotonic()
        for st in msg.status:
            self.rollup.update(st.name, level_of(st.level), st.message,
                               {kv.key: kv.value for kv in st.values}, st.hardware_id, now_s)

    def _publish(self) -> None:
        summary = self.rollup.evaluate(time.monotonic())

        def status(path: str, item: Item, values: dict) -> object:
            return make_status(path, item.hardware_id, item.level, item.message, values)
        statuses = [status(COACH_NAME, summary.coach, summary.coach.values)]
        for node in summary.nodes:
            statuses.append(status(f'{COACH_NAME}/{node.name}', node, {**node.values, **_age(node)}))
            for task in summary.tasks.get(node.name, []):
                statuses.append(status(f'{COACH_NAME}/{node.name}/{task.name.partition(": ")[2]}', task,
                                       {**task.values, **_age(task)}))
        for topic in summary.topics:
            statuses.append(status(TOPICS_PREFIX + topic.name.lstrip('/'), topic, {**topic.values, **_age(topic)}))
        arr = DiagnosticArray(status=statuses)
        arr.header.stamp = self.get_clock().now().to_msg()
        self._pub.publish(arr)


def _age(item: Item) -> dict[str, float]:
    return {} if item.age_s is None else {'age_s': round(item.age_s, 2)}


def main(argv: list[str] | None = None) -> int:
    return run_node(AggregatorNode, sys.argv if argv is None else argv, name='aba-aggregator')


if __name__ == '__main__':
    sys.exit(main())
