"""ROS messages of a `coach_run.Event` (no rclpy needed): one translation for the live bridge and
for the bag writer, so both carry identical messages; the messages themselves are built by
`aba_acquisition.msg_conv`, as the acquisition nodes build theirs.

gps/vel follows nmea_navsat_driver: twist.linear.x = east, linear.y = north velocity [m/s].
"""
from __future__ import annotations

from aba_acquisition.channels import Block
from aba_acquisition.msg_conv import block_to_msg, fix_to_msg, tacho_to_msg, velocity_to_msg

from .coach_run import SERVICE_GPS, Event, SimFix, SimTacho, SimVelocity


def event_to_msg(event: Event, aba_frame: str = 'aba', gps_frame: str = 'gps', tacho_frame: str = 'tacho'):
    """The ROS message of one event (on `event.topic`: its payload's topic in `aba_acquisition.topics`)."""
    p = event.payload
    if isinstance(p, Block):
        return block_to_msg(p, frame_id=aba_frame)
    if isinstance(p, SimFix):
        return fix_to_msg(p.stamp_ns, p.latitude_deg, p.longitude_deg, p.altitude_m, p.covariance_m2,
                          p.covariance_type, p.status, SERVICE_GPS, gps_frame)
    if isinstance(p, SimVelocity):
        return velocity_to_msg(p.stamp_ns, p.east_mps, p.north_mps, gps_frame)
    if isinstance(p, SimTacho):
        return tacho_to_msg(p.reading, p.pulses_per_revolution, p.wheel_diameter_m, tacho_frame)
    raise ValueError(f'unknown event payload {type(p).__name__} on {event.topic!r}')
