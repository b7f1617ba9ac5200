"""Republish every aba_msgs type received on `in/<Type>` to `out/<Type>` (a second process for
the message round-trip system test)."""
import sys

import rclpy
from rclpy.executors import ExternalShutdownException

from aba_acquisition.qos import EVENT_QOS
from support.msg_fill import MESSAGE_TYPES


def main() -> None:
    rclpy.init()
    node = rclpy.create_node('aba_msgs_echo')
    pubs = {}
    for cls in MESSAGE_TYPES:
        name = cls.__name__
        pubs[name] = node.create_publisher(cls, f'out/{name}', EVENT_QOS)
        node.create_subscription(cls, f'in/{name}', lambda m, n=name: pubs[n].publish(m), EVENT_QOS)
    print('ready', flush=True)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass


if __name__ == '__main__':
    sys.exit(main())
