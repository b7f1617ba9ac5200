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

from .fusion_config import DEFAULT_FUSION_CONFIG
from .geodesy import LocalPlane, heading_unit
from .register import Register
from . import trigger_kernel
from .trigger_kernel import MAX_WIDENED_HEADING_RAD, TriggerState, gate_limits  # noqa: F401 (re-exported)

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
    on_reversal: bool = False   # fired when the coach turned back before the trigger line


class RegisterPlane:
    """The register in the local plane (nose tips, through-route headings and unit vectors)."""

    def __init__(self, register: Register, plane: LocalPlane) -> None:
        self.crossings = register.crossings
        lat = np.array([c.lat_deg for c in self.crossings])
        lon = np.array([c.lon_deg for c in self.crossings])
        e, n = plane.to_en(lat, lon)
        self.en = np.stack([np.asarray(e, float), np.asarray(n, float)], axis=-1)
        self.heading_rad = np.radians([c.heading_deg for c in self.crossings])
        self.unit = heading_unit(self.heading_rad)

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

    CANDIDATE_MARGIN_M = 50.0     # the candidate set is rebuilt after the antenna moved this far

    def __init__(self, geometry: RegisterPlane, lateral_tolerance_m: float,
                 max_heading_error_deg: float, rearm_m: float,
                 min_curve_radius_m: float = DEFAULT_FUSION_CONFIG.min_curve_radius_m) -> None:
        self.geometry = geometry
        self.min_curve_radius_m = min_curve_radius_m   # the line's tightest curve (fusion's)
        self.lateral_tolerance_m = lateral_tolerance_m
        self.max_heading_error_rad = math.radians(max_heading_error_deg)
        self.rearm_m = rearm_m
        # candidates, armed and quiet crossings: arrays, so that the compiled tacho step runs it
        self.state = TriggerState(geometry.en, geometry.unit, rearm_m, self.lateral_tolerance_m,
                                  self.max_heading_error_rad, self.CANDIDATE_MARGIN_M)
        self._unit = geometry.unit.tolist()
        self._en = geometry.en.tolist()

    def _near_candidates(self, east_m: float, north_m: float, reach_m: float) -> list[int]:
        """Crossings that can be within `reach_m` of the antenna (`trigger_kernel.near_candidates`)."""
        st = self.state
        n = trigger_kernel.near_candidates(st.frames, st.meta_i, st.meta_f, st.lists, float(east_m), float(north_m),
                                           float(reach_m))
        return st.lists[trigger_kernel.CAND, :n].tolist()

    def passed_behind(self, antenna_en, motion_heading_rad: float, travelled_m: float, trigger_m: float,
                      lateral_sigma_m: float, heading_sigma_rad: float,
                      travelled_sigma_m: float) -> list[tuple[Triggered, float]]:
        """Crossings the antenna passed before the position was known (issue 16: a run that starts
        in a tunnel), each with the distance run since (the arc).

        A crossing counts when one circular curve of R >= `min_curve_radius_m` (or a straight) joins
        its through route, either way, to the antenna and its heading (`_on_one_curve`), the arc lying
        behind the trigger line and within the distance run (`travelled_m` + 3
        `travelled_sigma_m`). Each one is made quiet, so `step` never fires it again. An S-curve
        before the first position is not modelled: its crossings are not found."""
        east, north = float(antenna_en[0]), float(antenna_en[1])
        reach = travelled_m + 3.0 * travelled_sigma_m
        out = []
        for i in self._near_candidates(east, north, reach):
            dx, dy = east - self._en[i][0], north - self._en[i][1]
            chord = math.hypot(dx, dy)
            if chord > reach:
                continue
            direction, arc = self._on_one_curve(i, dx, dy, motion_heading_rad, reach, trigger_m,
                                                math.hypot(heading_sigma_rad, lateral_sigma_m / max(chord, 1.0)))
            if direction is None:
                continue
            self.mark_passed(Triggered(i, direction))
            out.append((Triggered(i, direction), arc))
        return sorted(out, key=lambda t: -t[1])            # in the order they were passed

    def mark_passed(self, trig: Triggered) -> None:
        """A passage produced elsewhere (placed back, re-traced): `step` does not fire it again."""
        st = self.state
        trigger_kernel.mark_passed(st.lists, st.dirs, st.meta_i, trig.index, _CODE[trig.direction])

    def quiet_for(self, index: int) -> str | None:
        """The direction crossing `index` fired for and is quiet in, if any."""
        return _DIRECTION.get(self.state.dirs.item(trigger_kernel.QUIET_DIR, index))

    CURVE_SLACK_RAD = math.radians(2.0)   # register heading, transition curves

    def _on_one_curve(self, i: int, dx: float, dy: float, motion_heading_rad: float, reach_m: float,
                      trigger_m: float, sigma_rad: float) -> tuple[str | None, float]:
        """Whether one circular curve (R >= `min_curve_radius_m`) joins crossing `i` (its through route,
        either way) to the antenna (its heading), with the antenna `dx, dy` from the nose tip: the
        chord then points half-way between the two headings (within 3 `sigma_rad` + slack) and
        the arc is no longer than the distance run. Returns the direction and the arc length."""
        ux, uy = self._unit[i]
        bearing = math.atan2(dx, dy)
        chord = math.hypot(dx, dy)
        for direction, h in (('facing', math.atan2(ux, uy)), ('trailing', math.atan2(-ux, -uy))):
            turn = math.remainder(motion_heading_rad - h, math.tau)
            if abs(math.remainder(bearing - h - 0.5 * turn, math.tau)) > 3.0 * sigma_rad + self.CURVE_SLACK_RAD:
                continue
            if abs(turn) < 1e-6:
                arc = chord
            else:
                radius = chord / (2.0 * math.sin(0.5 * abs(turn)))
                arc = radius * abs(turn)
                if radius < self.min_curve_radius_m:
                    continue
            if trigger_m <= arc <= reach_m:
                return direction, arc
        return None, 0.0

    def step(self, antenna_en, motion_heading_rad: float, trigger_m: float,
             lateral_sigma_m: float = 0.0, heading_sigma_rad: float = 0.0,
             reversal_fire_m: float = math.inf) -> list[Triggered]:
        """The along-track, lateral and heading test (`RegisterPlane.frame`) for the crossings
        within reach only (`trigger_kernel.step`). At a reversal of the coach (the caller passes a
        finite `reversal_fire_m` at that step only) a crossing armed for the old direction, abeam,
        fires `on_reversal` if the antenna was at least `reversal_fire_m` past its nose tip (the
        wheels ran over it before the trigger line); otherwise, and always when the direction of
        a crossing flips for another reason, it is dropped. Fires of a reversal come first, in the
        order their crossings were armed, then new fires in register order."""
        n = trigger_kernel.step(*self.state.arrays(), float(antenna_en[0]), float(antenna_en[1]),
                                float(motion_heading_rad), float(trigger_m), float(lateral_sigma_m),
                                float(heading_sigma_rad), float(reversal_fire_m))
        return self.fired(n)

    def fired(self, n: int) -> list[Triggered]:
        """The first `n` rows the compiled step wrote (`trigger_kernel.step`, `tacho_kernel.step`)."""
        return [Triggered(i, _DIRECTION[d], bool(back)) for i, d, back in self.state.fired[:n].tolist()] if n else []


_CODE = {'facing': 1, 'trailing': -1}
_DIRECTION = {1: 'facing', -1: 'trailing'}
