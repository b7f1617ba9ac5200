"""Translate between the ROS-free `Block` and `aba_msgs/AbaBlock` (no rclpy needed).

Filling `float32[]` from bytes via array.array is ~250x faster than assigning an ndarray
(docs/ros2-from-pypi.md), which matters at 8 x 25.6 kHz.
"""
from __future__ import annotations

import array

import numpy as np
from aba_msgs.msg import AbaBlock, AbaChannel
from builtin_interfaces.msg import Time

from .channels import Block, ChannelInfo


def ns_to_stamp(ns: int) -> Time:
    return Time(sec=int(ns // 1_000_000_000), nanosec=int(ns % 1_000_000_000))


def stamp_to_ns(stamp) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def float32_field(values: np.ndarray) -> array.array:
    """A float32 array in the form rosidl assigns fastest."""
    out = array.array('f')
    out.frombytes(np.ascontiguousarray(values, dtype=np.float32).tobytes())
    return out


def channel_to_msg(ch: ChannelInfo) -> AbaChannel:
    return AbaChannel(name=ch.name, unit=ch.unit, axle=ch.axle, side=ch.side, axis=ch.axis,
                      offset_from_gps_m=ch.offset_from_gps_m, range_mps2=ch.range_mps2)


def channel_from_msg(msg) -> ChannelInfo:
    return ChannelInfo(name=msg.name, unit=msg.unit, axle=int(msg.axle), side=msg.side, axis=msg.axis,
                       offset_from_gps_m=float(msg.offset_from_gps_m), range_mps2=float(msg.range_mps2))


def block_to_msg(block: Block, frame_id: str = 'aba') -> AbaBlock:
    msg = AbaBlock()
    msg.header.stamp = ns_to_stamp(block.stamp_ns)
    msg.header.frame_id = frame_id
    msg.sequence = int(block.sequence)
    msg.first_sample_index = int(block.first_sample_index)
    msg.sample_rate_hz = float(block.sample_rate_hz)
    msg.samples_per_channel = block.n_samples
    msg.channels = [channel_to_msg(c) for c in block.channels]
    msg.data = float32_field(block.data.ravel())
    msg.clipped = [bool(c) for c in block.clipped]
    return msg


def block_from_msg(msg) -> Block:
    """Works for rclpy messages and for the objects rosbags / mcap-ros2 decoders return."""
    channels = tuple(channel_from_msg(c) for c in msg.channels)
    n = int(msg.samples_per_channel)
    data = np.frombuffer(memoryview(msg.data).cast('B') if isinstance(msg.data, array.array)
                         else np.asarray(msg.data, dtype=np.float32).tobytes(),
                         dtype=np.float32).reshape(len(channels), n)
    return Block(sequence=int(msg.sequence), first_sample_index=int(msg.first_sample_index),
                 sample_rate_hz=float(msg.sample_rate_hz), stamp_ns=stamp_to_ns(msg.header.stamp),
                 channels=channels, data=data, clipped=np.asarray(list(msg.clipped), dtype=bool))
