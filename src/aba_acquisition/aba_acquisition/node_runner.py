"""Entry-point helper shared by the acquisition nodes: bad parameters exit non-zero, clearly."""
from __future__ import annotations

import sys

import rclpy
from rclpy.executors import ExternalShutdownException


def run_node(node_class, argv=None) -> int:
    """Construct and spin `node_class`; a failure in its constructor (a parameter that breaks
    its check, a wrong type from a params file, a missing driver) prints one line and returns 2."""
    try:
        rclpy.init(args=argv)
        node = node_class()
    except Exception as exc:
        print(f'{node_class.__name__}: {exc}', file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0
