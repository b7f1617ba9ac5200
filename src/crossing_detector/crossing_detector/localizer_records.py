"""Typed input records of the `Localizer` core, and the one set of message -> record rules.

Every producer of localizer input turns what it holds into these records: `localizer_input`
(ROS messages, live node and rosbags), `batch` (CDR arrays of a recorded bag), the simulators
(`localizer_sim`, the sim-bridge benchmarks) and the tests; `Localizer.feed` takes them. The rules
that turn a NavSatFix or TwistStamped into a record (unknown covariance, NO_FIX, a non-finite
velocity) live here only (`fix_record`, `velocity_record`).

An ABA block is `aba_acquisition.channels.Block` itself (or the batch path's lazily decoded
`batch.LazyBlock`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from aba_acquisition.channels import Block

NAVSAT_NO_FIX = -1               # sensor_msgs/NavSatStatus.STATUS_NO_FIX
COVARIANCE_TYPE_UNKNOWN = 0      # sensor_msgs/NavSatFix.COVARIANCE_TYPE_UNKNOWN


@dataclass(frozen=True, slots=True)
class TachoInput:
    """A tachometer reading: cumulative distance (signed), direction (+1, -1, 0 unknown), speed."""
    stamp_ns: int
    distance_m: float
    direction: int = 0
    speed_mps: float | None = None


@dataclass(frozen=True, slots=True, eq=False)
class FixInput:
    """A GPS fix; `covariance_enu` is the row-major 3x3 ENU covariance [m^2] (None: unknown)."""
    stamp_ns: int
    lat_deg: float
    lon_deg: float
    covariance_enu: np.ndarray | None = None
    has_fix: bool = True


@dataclass(frozen=True, slots=True)
class VelocityInput:
    """GPS velocity over ground (ENU)."""
    stamp_ns: int
    v_east_mps: float
    v_north_mps: float


LocalizerInput = TachoInput | FixInput | VelocityInput | Block


def fix_record(stamp_ns: int, lat_deg: float, lon_deg: float, covariance: Sequence[float] | np.ndarray,
               covariance_type: int, status: int) -> FixInput:
    """A NavSatFix's fields as a record: the covariance is unknown for COVARIANCE_TYPE_UNKNOWN,
    there is no fix for status NO_FIX (or below)."""
    cov = None if int(covariance_type) == COVARIANCE_TYPE_UNKNOWN else np.asarray(covariance, dtype=float)
    return FixInput(int(stamp_ns), float(lat_deg), float(lon_deg), cov, int(status) > NAVSAT_NO_FIX)


def velocity_record(stamp_ns: int, v_east_mps: float, v_north_mps: float) -> VelocityInput | None:
    """A TwistStamped's linear x (east) and y (north) as a record; None (skipped) when not finite."""
    ve, vn = float(v_east_mps), float(v_north_mps)
    if not (math.isfinite(ve) and math.isfinite(vn)):
        return None
    return VelocityInput(int(stamp_ns), ve, vn)


def tacho_record(stamp_ns: int, distance_m: float, direction: int, speed_mps: float) -> TachoInput:
    """An aba_msgs/Tacho's fields as a record."""
    return TachoInput(int(stamp_ns), float(distance_m), int(direction), float(speed_mps))
