"""Entry-point helper shared by the suite's nodes: bad parameters exit non-zero, clearly, and
SIGINT/SIGTERM stop a node with its ROS context still up, so it can publish what it still holds."""
from __future__ import annotations

import os
import signal
import sys
import threading
import time

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor, TimeoutException
from rclpy.signals import SignalHandlerOptions

from .qos import use_fastdds_profile

SPIN_PERIOD_S = 0.1   # how often the spin loop looks at the stop flag
DRAIN_MAX_S = 10.0    # on stop: at most this long for the callbacks of what has already arrived


def run_node(node_class, argv=None, name: str | None = None, **kwargs) -> int:
    """Construct `node_class(**kwargs)` and spin it; a failure in its constructor (a parameter
    that breaks its check, a wrong type from a params file, a missing driver) prints one line,
    prefixed `name` (default: the class name), and ends the process with exit code 2.

    rclpy's own signal handlers would shut the context down on SIGINT, before the node could
    publish its last messages. Here SIGINT and SIGTERM only set a flag; the callbacks of the
    messages already received then run, the node's `finish()` method, if it has one, runs with
    the context up (the localizer publishes the passages still waiting in its queue), and the
    node is destroyed. Every node runs with the suite's Fast DDS profile (`qos.use_fastdds_profile`:
    bounded keep-all readers, a 50 ms writer heartbeat). A node that shuts the context down
    itself (the bridge at the end of its scenario) ends the loop too, and so does a node that sets
    a non-zero `exit_code` attribute (the recorder after a write error): that is the return value."""
    use_fastdds_profile()
    try:
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
        node = node_class(**kwargs)
    except Exception as exc:
        print(f'{name or node_class.__name__}: {exc}', file=sys.stderr, flush=True)
        sys.stdout.flush()
        # Exit without tearing DDS down: Fast DDS 2.14 can deadlock destroying a participant
        # that other participants are still discovering (seen with six nodes failing at once:
        # DomainParticipant::set_listener spinning against onReaderDiscovery). A node that
        # failed to start has nothing to save.
        os._exit(2)
    stop = threading.Event()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda _s, _f: stop.set())
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    try:
        while not stop.is_set() and rclpy.ok() and not getattr(node, 'exit_code', 0):
            executor.spin_once(timeout_sec=SPIN_PERIOD_S)
        if rclpy.ok():
            _drain(executor, DRAIN_MAX_S)
        finish = getattr(node, 'finish', None)
        if finish is not None and rclpy.ok():
            finish()
    except ExternalShutdownException:
        pass
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return int(getattr(node, 'exit_code', 0) or 0)


def _drain(executor: SingleThreadedExecutor, max_s: float) -> None:
    """Run the callbacks that are ready now, until none is (or `max_s` has passed)."""
    deadline = time.monotonic() + max_s
    while time.monotonic() < deadline:
        try:
            handler, _, _ = executor.wait_for_ready_callbacks(timeout_sec=0.0)
        except TimeoutException:
            return
        handler()
        if handler.exception() is not None:
            raise handler.exception()
