"""HeldPublisher over real DDS: messages wait, in order, until a subscription has matched (or the
timeout), and none is lost."""
import time

import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from std_msgs.msg import String

from aba_acquisition.held_publisher import HeldPublisher
from aba_acquisition.qos import EVENT_QOS


def spin_until(executor, predicate, timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while not predicate() and time.monotonic() < deadline:
        executor.spin_once(timeout_sec=0.05)
    return predicate()


def run(topic: str, min_subscribers: int, timeout_s: float, n_subscribers: int):
    ctx = Context()
    rclpy.init(context=ctx)
    executor = SingleThreadedExecutor(context=ctx)
    node = rclpy.create_node('held_publisher_test', context=ctx)
    try:
        executor.add_node(node)
        pub = HeldPublisher(node, String, topic, EVENT_QOS, min_subscribers, timeout_s)
        for i in range(3):
            pub.publish(String(data=f'm{i}'))
        spin_until(executor, lambda: False, 0.5)
        held_before = pub.held
        got = []
        for _ in range(n_subscribers):
            node.create_subscription(String, topic, lambda m: got.append(m.data), EVENT_QOS)
        start = time.monotonic()
        spin_until(executor, lambda: len(got) == 3 * n_subscribers, 30.0)
        pub.publish(String(data='m3'))                     # after the release: directly
        spin_until(executor, lambda: len(got) == 4 * n_subscribers, 10.0)
        return held_before, got, time.monotonic() - start
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=ctx)


def test_messages_wait_for_the_subscriber_and_arrive_in_order():
    held_before, got, _ = run('held_a', min_subscribers=1, timeout_s=30.0, n_subscribers=1)
    assert held_before == 3                               # nobody listening: held, not lost
    assert got == ['m0', 'm1', 'm2', 'm3']


def test_the_timeout_releases_to_the_subscribers_there_are():
    held_before, got, waited_s = run('held_b', min_subscribers=2, timeout_s=2.0, n_subscribers=1)
    assert held_before == 3
    assert got == ['m0', 'm1', 'm2', 'm3']
    assert waited_s >= 1.0                                # 2 s after start, not at the first match
