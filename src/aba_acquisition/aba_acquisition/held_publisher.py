"""A publisher that holds its messages until enough subscriptions have matched it.

Events (crossing passages, assessments) are published once, with VOLATILE durability: a
subscriber whose participant is discovered a few seconds late (a loaded machine, a fast replay)
misses the first ones. With ``min_subscribers`` the messages wait, in order, until this very
writer has that many matched subscriptions (DDS matching, not the ROS graph), or until
``timeout_s`` after start; then they go out in order and later ones directly. Nothing is dropped.
"""
from __future__ import annotations

import collections
import time

CHECK_PERIOD_S = 0.05


class HeldPublisher:
    """`publish` like a publisher; `held` messages wait until `min_subscribers` have matched."""

    def __init__(self, node, msg_type, topic: str, qos, min_subscribers: int = 0, timeout_s: float = 30.0) -> None:
        if min_subscribers < 0 or not timeout_s > 0:
            raise ValueError(f'min_subscribers must be >= 0 and timeout_s > 0, got {min_subscribers}, {timeout_s}')
        self.node = node
        self.publisher = node.create_publisher(msg_type, topic, qos)
        self.min_subscribers = int(min_subscribers)
        self._deadline = time.monotonic() + timeout_s
        self._held: collections.deque = collections.deque()
        self._open = self.min_subscribers == 0
        self._timer = None if self._open else node.create_timer(CHECK_PERIOD_S, self._check)

    @property
    def held(self) -> int:
        """Messages waiting for subscribers."""
        return len(self._held)

    def publish(self, msg) -> None:
        if not self._open:
            self._check()
        if self._open:
            self.publisher.publish(msg)
        else:
            self._held.append(msg)

    def release(self, reason: str = '') -> None:
        """Publish what is held now and everything later directly."""
        if self._open:
            return
        self._open = True
        if self._timer is not None:
            self._timer.cancel()
        if reason:
            self.node.get_logger().warn(f'{self.publisher.topic_name}: {reason}; publishing {len(self._held)} '
                                        f'held messages to {self.publisher.get_subscription_count()} subscribers')
        while self._held:
            self.publisher.publish(self._held.popleft())

    def _check(self) -> None:
        matched = self.publisher.get_subscription_count()
        if matched >= self.min_subscribers:
            self.release()
        elif time.monotonic() > self._deadline:
            self.release(f'{matched} of {self.min_subscribers} subscribers after the wait timeout')
