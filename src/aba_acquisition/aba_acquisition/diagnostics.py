"""`/diagnostics` publishing after diagnostic_updater's conventions (not on PyPI):
status name "<node>: <task>", a hardware_id, levels OK/WARN/ERROR/STALE as bytes, 1 s period.

A task is a callable returning ``(level, message, {key: value})``; `RateCounter` is the
ROS-free piece behind a frequency status with tolerance.
"""
from __future__ import annotations

import time
from typing import Callable, Mapping

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

from . import topics
from .qos import qos_of

OK = DiagnosticStatus.OK
WARN = DiagnosticStatus.WARN
ERROR = DiagnosticStatus.ERROR
STALE = DiagnosticStatus.STALE

Task = Callable[[], tuple[int, str, Mapping[str, object]]]


def level_of(level: bytes | bytearray | int) -> int:
    """A DiagnosticStatus level as an int (rclpy gives bytes, b'\\x00', the rosbags decoder ints)."""
    return level[0] if isinstance(level, (bytes, bytearray)) else int(level)


def make_status(name: str, hardware_id: str, level: int, message: str,
                values: Mapping[str, object] | None = None) -> DiagnosticStatus:
    """A DiagnosticStatus with every value rendered as text (floats with 6 significant digits)."""
    def text(v: object) -> str:
        return f'{v:.6g}' if isinstance(v, float) else str(v)
    # rclpy defines DiagnosticStatus.OK etc. as bytes (b'\x00'), so accept those as well as ints
    level_byte = bytes(level[:1]) if isinstance(level, (bytes, bytearray)) else bytes([int(level)])
    return DiagnosticStatus(level=level_byte, name=name, message=message, hardware_id=hardware_id,
                            values=[KeyValue(key=str(k), value=text(v)) for k, v in (values or {}).items()])


class RateCounter:
    """Counts events and reports the rate over the last period against an expected rate."""

    def __init__(self, expected_hz: float, tolerance: float = 0.1) -> None:
        self.expected_hz = expected_hz
        self.tolerance = tolerance
        self.total = 0
        self._count = 0
        self._t0 = time.monotonic()

    def tick(self, n: int = 1) -> None:
        self.total += n
        self._count += n

    def take(self) -> tuple[int, str, dict]:
        now = time.monotonic()
        rate = self._count / max(now - self._t0, 1e-9)
        self._count, self._t0 = 0, now
        low, high = self.expected_hz * (1 - self.tolerance), self.expected_hz * (1 + self.tolerance)
        if self.total == 0:
            level, msg = STALE, 'no data yet'
        elif low <= rate <= high:
            level, msg = OK, 'rate nominal'
        else:
            level, msg = WARN, f'rate {rate:.3g} Hz outside [{low:.3g}, {high:.3g}] Hz'
        return level, msg, {'rate_hz': rate, 'expected_hz': self.expected_hz, 'total': self.total}


class Diagnostics:
    """Publishes the node's tasks on /diagnostics every `period_s`, plus statuses pushed by the node."""

    def __init__(self, node, hardware_id: str, period_s: float = 1.0) -> None:
        self._node = node
        self.hardware_id = hardware_id
        self._tasks: list[tuple[str, Task]] = []
        self._pub = node.create_publisher(DiagnosticArray, topics.DIAGNOSTICS.name, qos_of(topics.DIAGNOSTICS))
        self._timer = node.create_timer(period_s, self.update)

    def add_task(self, task_name: str, task: Task) -> None:
        self._tasks.append((f'{self._node.get_name()}: {task_name}', task))

    def update(self) -> None:
        statuses = []
        for name, task in self._tasks:
            try:
                level, message, values = task()
            except Exception as exc:  # a broken task must show up, not kill the node
                level, message, values = ERROR, f'diagnostic task failed: {exc}', {}
            statuses.append(make_status(name, self.hardware_id, level, message, values))
        self.publish(statuses)

    def publish(self, statuses: list[DiagnosticStatus]) -> None:
        if statuses:
            arr = DiagnosticArray(status=statuses)
            arr.header.stamp = self._node.get_clock().now().to_msg()
            self._pub.publish(arr)
