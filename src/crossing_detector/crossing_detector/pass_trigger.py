"""Passage geometry: when the train passes a register crossing, in which direction, and which
instrumented wheels run over its nose (thesis 4.3.2 facing/trailing, 4.3.3 leading/rear wheel).

Coordinates: the local east/north plane of `geodesy`. For a crossing with through-route heading
``h`` (closure rail -> nose tip), a train whose running direction is within 90 deg of ``h`` passes
*facing*, else *trailing*. The along-track coordinate ``x`` of a point is its distance past the
nose tip, positive in the running direction; ``lateral`` is its offset to the left.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from aba_acquisition.channels import ChannelInfo

from .geodesy import LocalPlane, heading_unit
from .register import Register

_FLIP = {'left': 'right', 'right': 'left'}


def nose_side_running(nose_side: str, direction: str) -> str:
    """The nose rail seen in the running direction (register sides look along the facing way)."""
    return nose_side if direction == 'facing' else _FLIP[nose_side]


def channel_side_running(side: str, motion_sign: int) -> str:
    """A channel's side seen in the running direction (channel sides are seen in the coach's
    forward direction; a coach running in reverse swaps them)."""
    return side if motion_sign > 0 else _FLIP[side]


def wheel_positions_m(channels: Sequence[ChannelInfo], motion_sign: int) -> dict[str, float]:
    """Along-track position of each channel's axle box relative to the antenna, positive in the
    running direction (``offset_from_gps_m`` is positive towards the coach's front)."""
    return {c.name: c.offset_from_gps_m * (1 if motion_sign > 0 else -1) for c in channels}


def nose_channels(channels: Sequence[ChannelInfo], nose_side: str, direction: str,
                  motion_sign: int, same_axle_tolerance_m: float = 0.2) -> list[tuple[ChannelInfo, str]]:
    """Vertical channels on the rail of the crossing nose, each with its wheel role.

    The leading wheel is the instrumented axle furthest ahead in the running direction (thesis
    4.3.3: wheel 1 leads in the facing direction, wheel 2 in the trailing direction of the same
    run); every other instrumented axle is a rear wheel.
    """
    vertical = [c for c in channels if c.axis == 'vertical']
    if not vertical:
        return []
    pos = wheel_positions_m(vertical, motion_sign)
    front = max(pos.values())
    side = nose_side_running(nose_side, direction)
    return [(c, 'leading' if pos[c.name] >= front - same_axle_tolerance_m else 'rear')
            for c in vertical if channel_side_running(c.side, motion_sign) == side]


@dataclass(frozen=True)
class Triggered:
    index: int            # crossing index in the register
    direction: str        # 'facing' | 'trailing'


class RegisterPlane:
    """The register in the local plane, with a vectorised passage test."""

    def __init__(self, register: Register, plane: LocalPlane) -> None:
        self.crossings = register.crossings
        lat = np.array([c.lat_deg for c in self.crossings])
        lon = np.array([c.lon_deg for c in self.crossings])
        e, n = plane.to_en(lat, lon)
        self.en = np.stack([np.asarray(e, float), np.asarray(n, float)], axis=-1)
        self.heading_rad = np.radians([c.heading_deg for c in self.crossings])
        self.unit = heading_unit(self.heading_rad)

    def frame(self, point_en: np.ndarray, motion_heading_rad: float):
        """Per crossing: (facing mask, along-track x of the point, lateral offset, |cos| between
        running direction and through route)."""
        m = np.array([math.sin(motion_heading_rad), math.cos(motion_heading_rad)])
        cos_dir = self.unit @ m
        facing = cos_dir >= 0
        sign = np.where(facing, 1.0, -1.0)
        d = np.asarray(point_en, float)[None, :] - self.en
        along = sign * np.einsum('ij,ij->i', d, self.unit)
        # left of the running direction (sign * u rotated +90 deg)
        lateral = sign * (-d[:, 0] * self.unit[:, 1] + d[:, 1] * self.unit[:, 0])
        return facing, along, lateral, np.abs(cos_dir)

    def along_of(self, index: int, point_en: np.ndarray, direction: str) -> float:
        """Along-track x of a point past crossing `index`'s nose tip, for a passage direction."""
        sign = 1.0 if direction == 'facing' else -1.0
        return float(sign * (np.asarray(point_en, float) - self.en[index]) @ self.unit[index])


class PassageTrigger:
    """Fires once per passage when the antenna reaches ``trigger_m`` past a nose tip, abeam within
    the lateral tolerance and running along the through route within the heading tolerance (both
    widened to 3 sigma of the fused state: after a long outage on a curve the dead-reckoned
    heading may be off by more than the tolerance, and the passage must still be reported,
    flagged by its sigma, not silently lost).

    A crossing is armed while the antenna is seen before its trigger line (within ``rearm_m``)
    and fires when it is seen past it, so a trigger line that moves with the position sigma is
    never stepped over. A crossing fired stays quiet until the antenna is ``rearm_m`` away from
    it or the running direction changed, so a GPS correction that moves the position back across
    the line does not invent a second passage.
    """

    def __init__(self, geometry: RegisterPlane, lateral_tolerance_m: float,
                 max_heading_error_deg: float, rearm_m: float) -> None:
        self.geometry = geometry
        self.lateral_tolerance_m = lateral_tolerance_m
        self.max_heading_error_rad = math.radians(max_heading_error_deg)
        self.rearm_m = rearm_m
        self._armed: dict[int, str] = {}      # crossing index -> direction it is approached in
        self._quiet: dict[int, str] = {}      # crossing index -> direction it fired for

    def step(self, antenna_en: np.ndarray, motion_heading_rad: float, trigger_m: float,
             lateral_sigma_m: float = 0.0, heading_sigma_rad: float = 0.0) -> list[Triggered]:
        facing, along, lateral, cos_dir = self.geometry.frame(antenna_en, motion_heading_rad)
        direction = np.where(facing, 'facing', 'trailing')
        near = np.abs(along) <= self.rearm_m + trigger_m
        for i in list(self._quiet):
            if not near[i] or direction[i] != self._quiet[i]:
                del self._quiet[i]
        tol = max(self.lateral_tolerance_m, 3.0 * lateral_sigma_m)
        min_cos = math.cos(min(max(self.max_heading_error_rad, 3.0 * heading_sigma_rad), math.radians(80.0)))
        abeam = near & (np.abs(lateral) <= tol) & (cos_dir >= min_cos)
        out: list[Triggered] = []
        for i in map(int, np.flatnonzero(near)):
            if i in self._quiet:
                continue
            if along[i] < trigger_m:
                self._armed[i] = str(direction[i])
            elif self._armed.get(i) == direction[i] and abeam[i]:
                del self._armed[i]
                self._quiet[i] = str(direction[i])
                out.append(Triggered(i, str(direction[i])))
        for i in list(self._armed):
            if not near[i] or direction[i] != self._armed[i]:
                del self._armed[i]
        return out
