"""Message -> `Localizer` core calls, shared by `localizer_node` (rclpy messages) and `batch`
(rosbags-decoded messages): the same field reads, so a replayed bag gives the same passages."""
from __future__ import annotations

import math

import numpy as np

from aba_acquisition import topics
from aba_acquisition.msg_conv import block_from_msg, stamp_to_ns

from .localizer import Localizer
from .passage import Passage

#: input kind -> its topic in the suite's table (`aba_acquisition.topics`)
INPUT_TOPICS: dict[str, topics.Topic] = {'aba': topics.ABA_RAW, 'tacho': topics.TACHO, 'fix': topics.GPS_FIX,
                                         'vel': topics.GPS_VEL}
#: input kind -> (default topic, ROS message type)
TOPICS = {kind: (t.name, t.msgtype) for kind, t in INPUT_TOPICS.items()}
#: localizer_node parameters that are not `LocalizerConfig` settings (the batch path skips them)
NODE_ONLY_PARAMS = ('register_path', 'outage_warn_s', 'wait_for_subscribers', 'wait_timeout_s')
NAVSAT_NO_FIX = -1
COVARIANCE_TYPE_UNKNOWN = 0


def handle(localizer: Localizer, kind: str, msg) -> list[Passage]:
    """Feed one message of input `kind` ('aba', 'tacho', 'fix', 'vel'); returns finished passages."""
    if kind == 'aba':
        return localizer.on_block(block_from_msg(msg))
    stamp = stamp_to_ns(msg.header.stamp)
    if kind == 'tacho':
        return localizer.on_tacho(stamp, float(msg.distance_m), int(msg.direction), float(msg.speed_mps))
    if kind == 'fix':
        cov = None
        if int(msg.position_covariance_type) != COVARIANCE_TYPE_UNKNOWN:
            cov = np.asarray(msg.position_covariance, dtype=float)
        return localizer.on_fix(stamp, float(msg.latitude), float(msg.longitude), cov,
                                has_fix=int(msg.status.status) > NAVSAT_NO_FIX)
    if kind == 'vel':
        ve, vn = float(msg.twist.linear.x), float(msg.twist.linear.y)
        if math.isfinite(ve) and math.isfinite(vn):
            return localizer.on_velocity(stamp, ve, vn)
        return []
    raise ValueError(f'unknown localizer input {kind!r}')
