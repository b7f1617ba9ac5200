"""Issue 2: every aba_msgs type crosses two processes over real DDS with every field intact
(float32 arrays of 25,600 samples included)."""
import os
import pathlib
import subprocess
import sys
import time

import pytest
import rclpy

from aba_acquisition.qos import EVENT_QOS
from support.msg_fill import LONG_ARRAY, MESSAGE_TYPES, differences, fill

HERE = pathlib.Path(__file__).resolve().parent


@pytest.fixture()
def echo_process():
    env = dict(os.environ, PYTHONPATH=f'{HERE}{os.pathsep}{os.environ.get("PYTHONPATH", "")}')
    proc = subprocess.Popen([sys.executable, str(HERE / 'support' / 'echo_node.py')], env=env,
                            stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == 'ready'
    yield proc
    proc.terminate()
    proc.wait(timeout=10)


def wait_until(node, predicate, timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if predicate():
            return True
        rclpy.spin_once(node, timeout_sec=0.05)
    return predicate()


def test_fill_sets_every_field_to_something_else_than_the_default():
    for cls in MESSAGE_TYPES:
        filled, default = fill(cls), cls()
        for field in cls.get_fields_and_field_types():
            assert differences(getattr(filled, field), getattr(default, field)), f'{cls.__name__}.{field}'


def test_every_message_type_round_trips_between_processes(echo_process):
    rclpy.init()
    try:
        node = rclpy.create_node('aba_msgs_roundtrip_test')
        sent = {cls.__name__: fill(cls, seed=k + 2) for k, cls in enumerate(MESSAGE_TYPES)}
        received = {}
        pubs = {}
        for cls in MESSAGE_TYPES:
            name = cls.__name__
            pubs[name] = node.create_publisher(cls, f'in/{name}', EVENT_QOS)
            node.create_subscription(cls, f'out/{name}', lambda m, n=name: received.setdefault(n, m), EVENT_QOS)
        assert wait_until(node, lambda: all(p.get_subscription_count() > 0 for p in pubs.values())
                          and all(node.count_publishers(f'out/{n}') > 0 for n in pubs), 20.0)
        # the echo's publishers must also have matched our subscriptions before we send
        assert wait_until(node, lambda: all(node.count_subscribers(f'out/{n}') > 0 for n in pubs), 20.0)
        for name, msg in sent.items():
            pubs[name].publish(msg)
        assert wait_until(node, lambda: len(received) == len(sent), 30.0), f'got only {sorted(received)}'
        for name, msg in sent.items():
            assert differences(msg, received[name]) == [], name
        assert len(received['AbaBlock'].data) == LONG_ARRAY
        assert len(received['CrossingAssessment'].sawp_band1) == LONG_ARRAY
    finally:
        rclpy.shutdown()
