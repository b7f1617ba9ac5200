"""Test helpers for the acquisition nodes: start a node executable, collect its messages."""
from __future__ import annotations

import os
import signal
import subprocess
import threading
import time
import itertools
from typing import Callable

import rclpy
from rclpy.executors import SingleThreadedExecutor

from aba_acquisition.qos import STREAM_QOS

_serial = itertools.count()


def start_node(executable: str, params: dict | None = None, params_file: str | None = None,
               env: dict | None = None, namespace: str | None = None) -> subprocess.Popen:
    """The node as a subprocess (`--ros-args -p name:=value ...`), stderr captured."""
    args = [executable, '--ros-args']
    if namespace:
        args += ['-r', f'__ns:={namespace}']
    if params_file:
        args += ['--params-file', str(params_file)]
    for k, v in (params or {}).items():
        if isinstance(v, bool):
            v = 'true' if v else 'false'
        elif isinstance(v, (list, tuple)):
            v = '[' + ','.join(repr(x) if isinstance(x, str) else str(x) for x in v) + ']'
        args += ['-p', f'{k}:={v}']
    return subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, **(env or {})})


def assert_nonsense_exits(executable: str, cases: list[tuple[dict, str]], timeout_s: float = 60.0) -> None:
    """Each (params, text): the node stops at start-up with exit code 2 and `text` on stderr.
    The processes run in parallel to keep the test short; none is left running."""
    procs = [start_node(executable, params) for params, _ in cases]
    try:
        for proc, (params, text) in zip(procs, cases):
            proc.wait(timeout_s)
            err = proc.stderr.read()
            assert proc.returncode == 2 and text in err, (params, err)
    finally:
        for proc in procs:
            if proc.poll() is None:
                proc.kill()
                proc.wait()


def stop_node(proc: subprocess.Popen, timeout_s: float = 10.0) -> tuple[int, str]:
    """SIGINT, wait; returns (exit code, stderr)."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout_s)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.returncode, proc.stderr.read()


class Collector:
    """Subscribes to topics in its own rclpy context and keeps every message received."""

    def __init__(self, topics: dict[str, type], qos=STREAM_QOS) -> None:
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(f'acq_test_collector_{os.getpid()}_{next(_serial)}', context=self.context)
        self.messages: dict[str, list] = {t: [] for t in topics}
        self._lock = threading.Lock()
        for topic, msg_type in topics.items():
            self.node.create_subscription(msg_type, topic, self._callback(topic), qos)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._running = True
        self._thread.start()

    def _callback(self, topic: str) -> Callable:
        def on_message(msg) -> None:
            with self._lock:
                self.messages[topic].append(msg)
        return on_message

    def _spin(self) -> None:
        while self._running and self.context.ok():
            self.executor.spin_once(timeout_sec=0.05)

    def get(self, topic: str) -> list:
        with self._lock:
            return list(self.messages[topic])

    def wait_for(self, predicate: Callable[[], bool], timeout_s: float = 20.0,
                 proc: subprocess.Popen | None = None) -> bool:
        """Poll `predicate` until true or timeout; stops early if `proc` exited."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            if predicate():
                return True
            if proc is not None and proc.poll() is not None:
                return predicate()
            time.sleep(0.02)
        return False

    def wait_count(self, topic: str, n: int, timeout_s: float = 20.0, proc=None) -> list:
        self.wait_for(lambda: len(self.messages[topic]) >= n, timeout_s, proc)
        return self.get(topic)

    def close(self) -> None:
        self._running = False
        self._thread.join(timeout=2.0)
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
