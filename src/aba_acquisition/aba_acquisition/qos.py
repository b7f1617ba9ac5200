"""QoS profiles shared by every node of the suite (docs/design.md, "Data flow and topics"),
reliable for raw streams, passages and assessments alike.

Raw-stream *publishers* are reliable so that both best-effort monitors and the subscribers
that must not lose a block (localizer, recorder) can match: a best-effort publisher cannot
serve a reliable subscriber (docs/ros2-from-pypi.md).
"""
from rclpy.qos import (DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy,
                       qos_profile_sensor_data)

#: best effort, keep last 5: for monitors that tolerate loss
SENSOR_QOS = qos_profile_sensor_data

#: raw 25.6 kHz blocks, GPS, tacho: reliable, a few seconds of 50 ms blocks kept
STREAM_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=200,
                        reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)

#: crossing passages and assessments: reliable, nothing dropped under bursts
EVENT_QOS = QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=500,
                       reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
