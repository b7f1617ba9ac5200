"""The suite's topics, one table: name, message type and QoS of every topic a node, tool or the
recorder publishes or subscribes (docs/design.md, "Data flow and topics"). ROS-free: QoS is plain
data (`QosSpec`); `aba_acquisition.qos` turns it into an rclpy `QoSProfile`, `bag` into the
offered-profile dicts of a bag's metadata.

Names are relative (a namespaced node gets them under its namespace), except `/diagnostics` and
`/diagnostics_agg`, which are global by convention (diagnostic_aggregator). Bags store the
fully qualified name (`Topic.bag_name`).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Iterable, Literal, Mapping


@dataclass(frozen=True)
class QosSpec:
    """A QoS profile as plain data (rclpy's policy names, lower case)."""

    reliability: Literal['reliable', 'best_effort'] = 'reliable'
    history: Literal['keep_last', 'keep_all'] = 'keep_last'
    depth: int = 10                   # keep_last only
    durability: Literal['volatile', 'transient_local'] = 'volatile'


#: raw 25.6 kHz blocks, GPS, tacho: reliable, a few seconds of 50 ms blocks kept. Publishers are
#: reliable so that best-effort monitors and lossless subscribers can both match.
STREAM = QosSpec(depth=200)
#: subscriptions that must not lose a stream message (localizer, recorder): reliable keep-all,
#: back-pressure instead of an overwrite (see `aba_acquisition.qos.LOSSLESS_QOS`)
LOSSLESS = QosSpec(history='keep_all', depth=0)
#: crossing passages, assessments, verdicts: reliable, nothing dropped under bursts
EVENT = QosSpec(depth=500)
#: best effort, keep last 5 (rclpy's sensor-data profile): for monitors that tolerate loss
SENSOR = QosSpec(reliability='best_effort', depth=5)
#: /diagnostics (every node's health, one array per period)
DIAGNOSTICS_QOS = QosSpec(depth=100)
#: /diagnostics_agg (the coach roll-up, one array per period)
AGGREGATE_QOS = QosSpec(depth=10)


@dataclass(frozen=True)
class Topic:
    """One topic of the suite."""

    name: str            # as nodes create it: 'aba/raw' (relative) or '/diagnostics'
    msgtype: str         # ROS 2 type name, 'aba_msgs/msg/AbaBlock'
    qos: QosSpec         # publishers' profile, and that of subscribers that tolerate a keep-last history
    lossless_qos: QosSpec  # subscribers that must not lose a message (the localizer, the recorder)
    recorded: bool = True  # in the recorder's default topic list

    @property
    def bag_name(self) -> str:
        """Fully qualified, as the recorder stores it: '/aba/raw'."""
        return self.name if self.name.startswith('/') else '/' + self.name


ABA_RAW = Topic('aba/raw', 'aba_msgs/msg/AbaBlock', STREAM, LOSSLESS)
GPS_FIX = Topic('gps/fix', 'sensor_msgs/msg/NavSatFix', STREAM, LOSSLESS)
GPS_VEL = Topic('gps/vel', 'geometry_msgs/msg/TwistStamped', STREAM, LOSSLESS)
GPS_TIME_REFERENCE = Topic('gps/time_reference', 'sensor_msgs/msg/TimeReference', STREAM, LOSSLESS)
TACHO = Topic('tacho', 'aba_msgs/msg/Tacho', STREAM, LOSSLESS)
PASSAGE = Topic('crossings/passage', 'aba_msgs/msg/CrossingPassage', EVENT, EVENT)
ASSESSMENT = Topic('crossings/assessment', 'aba_msgs/msg/CrossingAssessment', EVENT, EVENT)
CROSSING_HEALTH = Topic('crossings/health', 'aba_msgs/msg/CrossingHealth', EVENT, EVENT)
DIAGNOSTICS = Topic('/diagnostics', 'diagnostic_msgs/msg/DiagnosticArray', DIAGNOSTICS_QOS, DIAGNOSTICS_QOS)
DIAGNOSTICS_AGG = Topic('/diagnostics_agg', 'diagnostic_msgs/msg/DiagnosticArray', AGGREGATE_QOS, AGGREGATE_QOS,
                        recorded=False)

#: every topic of the suite, in data-flow order
ALL: tuple[Topic, ...] = (ABA_RAW, GPS_FIX, GPS_VEL, GPS_TIME_REFERENCE, TACHO, PASSAGE, ASSESSMENT,
                          CROSSING_HEALTH, DIAGNOSTICS, DIAGNOSTICS_AGG)
#: the sensor streams (what the acquisition nodes or the simulation bridge publish)
SENSOR_STREAMS: tuple[Topic, ...] = (ABA_RAW, GPS_FIX, GPS_VEL, TACHO)
#: fully qualified name -> topic
BY_BAG_NAME: dict[str, Topic] = {t.bag_name: t for t in ALL}
#: the recorder's default: fully qualified name -> message type
RECORDED: dict[str, str] = {t.bag_name: t.msgtype for t in ALL if t.recorded}


def by_name(name: str) -> Topic | None:
    """The suite topic called `name` ('aba/raw' or '/aba/raw'), None for any other."""
    return BY_BAG_NAME.get(name if name.startswith('/') else '/' + name)


def msgtype_of(name: str, discovered: Mapping[str, Iterable[str]]) -> str | None:
    """The message type of topic `name`: the table's for a suite topic, else the first type the ROS
    graph shows for it (`discovered`: `Node.get_topic_names_and_types()` as a dict), else None."""
    known = by_name(name)
    if known is not None:
        return known.msgtype
    return next(iter(discovered.get(name, ())), None)
