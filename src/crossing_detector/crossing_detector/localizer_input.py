"""Message -> `Localizer` input record (`localizer_records`), shared by `localizer_node` (rclpy
messages) and `batch` (rosbags-decoded messages): the same field reads, so a replayed bag gives the
same passages."""
from __future__ import annotations

from aba_acquisition import topics
from aba_acquisition.msg_conv import block_from_msg, stamp_to_ns

from .localizer import Localizer
from .localizer_records import LocalizerInput, fix_record, tacho_record, velocity_record
from .passage import Passage

#: input kind -> its topic in the suite's table (`aba_acquisition.topics`)
INPUT_TOPICS: dict[str, topics.Topic] = {'aba': topics.ABA_RAW, 'tacho': topics.TACHO, 'fix': topics.GPS_FIX,
                                         'vel': topics.GPS_VEL}
#: input kind -> (default topic, ROS message type)
TOPICS = {kind: (t.name, t.msgtype) for kind, t in INPUT_TOPICS.items()}
#: localizer_node parameters that are not `LocalizerConfig` settings (the batch path skips them)
NODE_ONLY_PARAMS = ('register_path', 'outage_warn_s', 'wait_for_subscribers', 'wait_timeout_s')


def to_record(kind: str, msg) -> LocalizerInput | None:
    """The input record of one message of input `kind` ('aba', 'tacho', 'fix', 'vel'); None for a
    message the core skips (a non-finite velocity)."""
    if kind == 'aba':
        return block_from_msg(msg)
    stamp = stamp_to_ns(msg.header.stamp)
    if kind == 'tacho':
        return tacho_record(stamp, msg.distance_m, msg.direction, msg.speed_mps)
    if kind == 'fix':
        return fix_record(stamp, msg.latitude, msg.longitude, msg.position_covariance,
                          msg.position_covariance_type, msg.status.status)
    if kind == 'vel':
        return velocity_record(stamp, msg.twist.linear.x, msg.twist.linear.y)
    raise ValueError(f'unknown localizer input {kind!r}')


def handle(localizer: Localizer, kind: str, msg) -> list[Passage]:
    """Feed one message of input `kind`; returns finished passages."""
    record = to_record(kind, msg)
    return [] if record is None else localizer.feed(record)
