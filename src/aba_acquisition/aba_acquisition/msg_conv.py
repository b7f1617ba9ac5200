"""The suite's sensor messages built from (and read into) its ROS-free records, one place per
message (no rclpy needed): `Block` <-> `aba_msgs/AbaBlock`, `TachoReading` -> `aba_msgs/Tacho`,
a GPS fix -> `sensor_msgs/NavSatFix`, an ENU velocity -> `geometry_msgs/TwistStamped`. The
acquisition nodes, the simulation bridge (live and to a bag) and the localizer's simulator all
build their messages here, so they carry identical fields.

Filling `float32[]` from bytes via array.array is ~250x faster than assigning an ndarray
(docs/ros2-from-pypi.md), which matters at 8 x 25.6 kHz.
"""
from __future__ import annotations

import array
import importlib
from typing import Sequence

import numpy as np
from aba_msgs.msg import AbaBlock, AbaChannel, Tacho
from builtin_interfaces.msg import Time
from geometry_msgs.msg import TwistStamped
from sensor_msgs.msg import NavSatFix, NavSatStatus

from .channels import Block, ChannelInfo
from .tacho import TachoReading

COVARIANCE_TYPE_DIAGONAL_KNOWN = NavSatFix.COVARIANCE_TYPE_DIAGONAL_KNOWN


def message_type_class(msgtype: str):
    """'sensor_msgs/msg/NavSatFix' (or 'sensor_msgs/NavSatFix') -> the rclpy message class."""
    from .bag.types import normalize_msgtype
    package, _, name = normalize_msgtype(msgtype).split('/')
    return getattr(importlib.import_module(f'{package}.msg'), name)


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


def tacho_to_msg(reading: TachoReading, pulses_per_revolution: int, wheel_diameter_m: float,
                 frame_id: str = 'tacho') -> Tacho:
    """aba_msgs/Tacho of one odometer reading; the stamp is that of its latest pulse."""
    msg = Tacho(pulses=int(reading.pulses), distance_m=float(reading.distance_m), speed_mps=float(reading.speed_mps),
                direction=int(reading.direction), pulses_per_revolution=int(pulses_per_revolution),
                wheel_diameter_m=float(wheel_diameter_m))
    msg.header.stamp = ns_to_stamp(reading.stamp_ns)
    msg.header.frame_id = frame_id
    return msg


def fix_to_msg(stamp_ns: int, latitude_deg: float, longitude_deg: float, altitude_m: float,
               covariance_m2: Sequence[float], covariance_type: int, status: int = NavSatStatus.STATUS_FIX,
               service: int = NavSatStatus.SERVICE_GPS, frame_id: str = 'gps') -> NavSatFix:
    """sensor_msgs/NavSatFix; `covariance_m2` is the 3x3 ENU position covariance, row-major (9
    values), or its diagonal (3 values); NaN position with STATUS_NO_FIX when there is no fix."""
    cov = [float(c) for c in covariance_m2]
    if len(cov) == 3:
        e, n, u = cov
        cov = [e, 0.0, 0.0, 0.0, n, 0.0, 0.0, 0.0, u]
    msg = NavSatFix(latitude=float(latitude_deg), longitude=float(longitude_deg), altitude=float(altitude_m),
                    position_covariance=cov, position_covariance_type=int(covariance_type))
    msg.status = NavSatStatus(status=int(status), service=int(service))
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.header.frame_id = frame_id
    return msg


def velocity_to_msg(stamp_ns: int, east_mps: float, north_mps: float, frame_id: str = 'gps') -> TwistStamped:
    """geometry_msgs/TwistStamped of an ENU velocity (nmea_navsat_driver: linear.x east, linear.y north)."""
    msg = TwistStamped()
    msg.header.stamp = ns_to_stamp(stamp_ns)
    msg.header.frame_id = frame_id
    msg.twist.linear.x, msg.twist.linear.y = float(east_mps), float(north_mps)
    return msg
