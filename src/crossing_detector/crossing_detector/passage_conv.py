"""Translate `Passage` to and from `aba_msgs/CrossingPassage` (no rclpy needed); also works on the
message objects that rosbags / mcap-ros2 decoders return."""
from __future__ import annotations

import numpy as np
from aba_msgs.msg import CrossingPassage

from aba_acquisition.msg_conv import float32_field, ns_to_stamp, stamp_to_ns

from .passage import DIRECTIONS, WHEELS, Passage


def passage_to_msg(p: Passage) -> CrossingPassage:
    msg = CrossingPassage()
    msg.header.stamp = ns_to_stamp(p.stamp_ns)
    msg.header.frame_id = 'track'
    for name in ('run_id', 'crossing_id', 'crossing_type', 'track', 'channel_name', 'side', 'flags'):
        setattr(msg, name, getattr(p, name))
    msg.direction = DIRECTIONS.index(p.direction)
    msg.wheel = WHEELS.index(p.wheel)
    msg.axle = int(p.axle)
    for name in ('speed_mps', 'latitude_deg', 'longitude_deg', 'sample_rate_hz', 'impact_distance_m',
                 'position_sigma_m', 'alignment_shift_m'):
        setattr(msg, name, float(getattr(p, name)))
    msg.first_sample_index = int(p.first_sample_index)
    msg.impact_index = int(p.impact_index)
    msg.aba = float32_field(p.aba)
    msg.distance_m = float32_field(p.distance_m)
    msg.complete = bool(p.complete)
    msg.impact_where_expected = bool(p.impact_where_expected)
    return msg


def passage_from_msg(msg) -> Passage:
    return Passage(
        crossing_id=msg.crossing_id, crossing_type=msg.crossing_type,
        direction=DIRECTIONS[int(msg.direction)], wheel=WHEELS[int(msg.wheel)],
        channel_name=msg.channel_name, speed_mps=float(msg.speed_mps),
        sample_rate_hz=float(msg.sample_rate_hz),
        aba=np.asarray(msg.aba, dtype=np.float32), distance_m=np.asarray(msg.distance_m, dtype=np.float32),
        impact_index=int(msg.impact_index), stamp_ns=stamp_to_ns(msg.header.stamp),
        first_sample_index=int(msg.first_sample_index), run_id=msg.run_id, track=msg.track,
        axle=int(msg.axle), side=msg.side, latitude_deg=float(msg.latitude_deg),
        longitude_deg=float(msg.longitude_deg), impact_distance_m=float(msg.impact_distance_m),
        position_sigma_m=float(msg.position_sigma_m), alignment_shift_m=float(msg.alignment_shift_m),
        impact_where_expected=bool(msg.impact_where_expected),
        complete=bool(msg.complete), flags=list(msg.flags))
