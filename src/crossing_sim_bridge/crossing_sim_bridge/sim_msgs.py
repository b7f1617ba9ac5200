"""ROS messages of a `coach_run.Event` (no rclpy needed): one translation for the live bridge and
for the bag writer, so both carry identical messages.

gps/vel follows nmea_navsat_driver: twist.linear.x = east, linear.y = north velocity [m/s].
"""
from __future__ import annotations

from aba_msgs.msg import Tacho
from geometry_msgs.msg import TwistStamped
from sensor_msgs.msg import NavSatFix, NavSatStatus

from aba_acquisition.msg_conv import block_to_msg, ns_to_stamp

from .coach_run import SERVICE_GPS, TOPIC_ABA, TOPIC_FIX, TOPIC_TACHO, TOPIC_VEL, Event

#: topic -> (ROS type name for bags, message class)
TOPIC_TYPES = {TOPIC_ABA: 'aba_msgs/msg/AbaBlock', TOPIC_FIX: 'sensor_msgs/msg/NavSatFix',
               TOPIC_VEL: 'geometry_msgs/msg/TwistStamped', TOPIC_TACHO: 'aba_msgs/msg/Tacho'}


def event_to_msg(event: Event, aba_frame: str = 'aba', gps_frame: str = 'gps', tacho_frame: str = 'tacho'):
    """The ROS message of one event."""
    p = event.payload
    if event.topic == TOPIC_ABA:
        return block_to_msg(p, frame_id=aba_frame)
    if event.topic == TOPIC_FIX:
        msg = NavSatFix()
        msg.header.stamp = ns_to_stamp(p.stamp_ns)
        msg.header.frame_id = gps_frame
        msg.status = NavSatStatus(status=p.status, service=SERVICE_GPS)
        msg.latitude, msg.longitude, msg.altitude = p.latitude_deg, p.longitude_deg, p.altitude_m
        msg.position_covariance = list(p.covariance_m2)
        msg.position_covariance_type = p.covariance_type
        return msg
    if event.topic == TOPIC_VEL:
        msg = TwistStamped()
        msg.header.stamp = ns_to_stamp(p.stamp_ns)
        msg.header.frame_id = gps_frame
        msg.twist.linear.x, msg.twist.linear.y = p.east_mps, p.north_mps
        return msg
    if event.topic == TOPIC_TACHO:
        msg = Tacho()
        r = p.reading
        msg.header.stamp = ns_to_stamp(r.stamp_ns)
        msg.header.frame_id = tacho_frame
        msg.pulses, msg.distance_m, msg.speed_mps, msg.direction = r.pulses, r.distance_m, r.speed_mps, r.direction
        msg.pulses_per_revolution = p.pulses_per_revolution
        msg.wheel_diameter_m = p.wheel_diameter_m
        return msg
    raise ValueError(f'unknown event topic {event.topic!r}')
