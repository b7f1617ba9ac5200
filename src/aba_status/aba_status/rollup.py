"""One status for the coach (ROS-free core of `aba-aggregator`), after diagnostic_aggregator.

Every node of the suite reports on `/diagnostics` under the diagnostic_updater convention
`"<node>: <task>"` (aba_acquisition.diagnostics). The rollup keeps the latest status of each
task and the arrival time of each watched topic, and rolls them up:

* a task is STALE when its node has not repeated it for `stale_timeout_s` (diagnostic_aggregator's
  `timeout`, 5 s by default: five of the suite's 1 s diagnostic periods), otherwise its own level;
* a node is the worst of its tasks; a node listed in `expected_nodes` that never reported is STALE;
* a watched topic is STALE before its first message and when it has been silent longer than its
  expected period (its `timeout_s`);
* the coach is the worst of all of them, ordered OK < WARN < ERROR < STALE as the levels of
  diagnostic_msgs/DiagnosticStatus: nothing silent or unheard-of is ever reported OK.

Statuses whose name is not `"<node>: <task>"` are not node health and are left out: the
detector's per-passage statuses (named after the crossing) carry verdicts about the track,
not about the coach.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Iterable, Mapping

from crossing_detector.evaluation import ERROR, LEVEL_NAMES, OK, STALE, WARN   # diagnostic_msgs levels
DEFAULT_STALE_TIMEOUT_S = 5.0
#: names on /diagnostics_agg: /coach, /coach/<node>, /coach/<node>/<task>, /coach/topics/<topic>
COACH_NAME = '/coach'
TOPICS_PREFIX = '/coach/topics/'


@dataclass
class Item:
    """One rolled-up entry: a task, a node, a topic or the coach."""
    name: str
    level: int
    message: str
    values: dict[str, str] = field(default_factory=dict)
    age_s: float | None = None          # since the last status / message; None: never seen
    hardware_id: str = ''


@dataclass
class Summary:
    coach: Item
    nodes: list[Item]                   # sorted by name
    tasks: dict[str, list[Item]]        # node -> its tasks, sorted by name
    topics: list[Item]


def split_name(name: str) -> tuple[str, str] | None:
    """`"detector_node: detector"` -> ('detector_node', 'detector'); None if not a node status."""
    node, sep, task = name.partition(': ')
    if not sep or not node or not task or ' ' in node:
        return None
    return node, task


def _node_message(tasks: list[Item], level: int) -> str:
    """One line for a node's row: its only task's message, else every task at the node's (worst)
    level, named, and how many of the node's tasks that is (e.g. aba_bringup's status per node)."""
    if len(tasks) == 1:
        return tasks[0].message
    worst = [i for i in tasks if i.level == level]
    if level == OK:
        return f'all {len(tasks)} tasks OK'
    named = '; '.join(f'{i.name.partition(": ")[2]}: {i.message}' for i in worst)
    return f'{len(worst)} of {len(tasks)} {LEVEL_NAMES[level]}: {named}'


class Rollup:
    """Latest task statuses and topic arrivals -> one coach status. Not thread-safe: feed it
    from one thread (the aggregator's executor). Times are monotonic seconds."""

    def __init__(self, stale_timeout_s: float = DEFAULT_STALE_TIMEOUT_S,
                 topic_timeouts_s: Mapping[str, float] | None = None,
                 expected_nodes: Iterable[str] = ()) -> None:
        if not stale_timeout_s > 0:
            raise ValueError(f'stale_timeout_s must be > 0, got {stale_timeout_s}')
        for topic, timeout_s in (topic_timeouts_s or {}).items():
            if not timeout_s > 0:
                raise ValueError(f'timeout of topic {topic!r} must be > 0 s, got {timeout_s}')
        self.stale_timeout_s = float(stale_timeout_s)
        self.topic_timeouts_s = dict(topic_timeouts_s or {})
        self.expected_nodes = list(expected_nodes)
        self._tasks: dict[tuple[str, str], tuple[Item, float]] = {}
        self._topic_seen: dict[str, float] = {}
        self._topic_count: dict[str, int] = {}

    def update(self, name: str, level: int, message: str, values: Mapping[str, str] | None = None,
               hardware_id: str = '', now_s: float = 0.0) -> bool:
        """Take one DiagnosticStatus; False (ignored) when it is not a `"<node>: <task>"` status."""
        parts = split_name(name)
        if parts is None:
            return False
        level = int(level)
        if level not in (OK, WARN, ERROR, STALE):
            level, message = ERROR, f'unknown level {level}: {message}'
        self._tasks[parts] = (Item(name, level, message, dict(values or {}), hardware_id=hardware_id), now_s)
        return True

    def topic_seen(self, topic: str, now_s: float) -> None:
        self._topic_seen[topic] = now_s
        self._topic_count[topic] = self._topic_count.get(topic, 0) + 1

    def evaluate(self, now_s: float) -> Summary:
        tasks: dict[str, list[Item]] = {}
        for (node, _task), (item, seen_s) in sorted(self._tasks.items()):
            age_s = max(now_s - seen_s, 0.0)
            if age_s > self.stale_timeout_s:
                level, message = STALE, f'no status for {age_s:.1f} s (last: {LEVEL_NAMES[item.level]} {item.message})'
            else:
                level, message = item.level, item.message
            tasks.setdefault(node, []).append(Item(item.name, level, message, item.values, age_s, item.hardware_id))
        nodes = []
        for node in sorted(set(tasks) | set(self.expected_nodes)):
            if node not in tasks:
                nodes.append(Item(node, STALE, 'no status received yet'))
                continue
            worst = max(tasks[node], key=lambda i: i.level)
            nodes.append(Item(node, worst.level, _node_message(tasks[node], worst.level),
                              {i.name.partition(': ')[2]: f'{LEVEL_NAMES[i.level]} {i.message}' for i in tasks[node]},
                              min(i.age_s for i in tasks[node] if i.age_s is not None)))   # all set above
        topics = [self._topic_item(topic, timeout_s, now_s)
                  for topic, timeout_s in sorted(self.topic_timeouts_s.items())]
        return Summary(self._coach(nodes, topics), nodes, tasks, topics)

    def _topic_item(self, topic: str, timeout_s: float, now_s: float) -> Item:
        values = {'expected_period_s': f'{timeout_s:g}', 'messages': str(self._topic_count.get(topic, 0))}
        seen_s = self._topic_seen.get(topic)
        if seen_s is None:
            return Item(topic, STALE, 'no message yet', values)
        age_s = max(now_s - seen_s, 0.0)
        if age_s > timeout_s:
            return Item(topic, STALE, f'silent for {age_s:.1f} s (expected within {timeout_s:g} s)', values, age_s)
        return Item(topic, OK, 'receiving', values, age_s)

    @staticmethod
    def _coach(nodes: list[Item], topics: list[Item]) -> Item:
        items = nodes + topics
        if not items:
            return Item('coach', STALE, 'nothing reported yet')
        level = max(i.level for i in items)
        bad = [i for i in items if i.level != OK]
        if not bad:
            message = f'all {len(nodes)} nodes and {len(topics)} topics OK'
        else:
            bad.sort(key=lambda i: -i.level)
            message = '; '.join(f'{LEVEL_NAMES[i.level]} {i.name}: {i.message}' for i in bad)
        values = {i.name: LEVEL_NAMES[i.level] for i in items}
        return Item('coach', level, message, values)
