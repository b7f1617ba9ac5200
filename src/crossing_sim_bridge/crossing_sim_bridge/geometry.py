"""Crossing geometry as the wheel's vertical trajectory through the wing-rail-to-nose transfer.

Coordinates: s is the position along the through route measured from the nose tip, positive from
the closure rail towards the nose (thesis 2.2.2: the origin lies in the plane across the nose
tip). Heights are of the running surface, upward positive, relative to the nominal rail top.

The running surface is the upper envelope of two longitudinal profiles (thesis 5.2.2, Figure 5.7:
cross-sections W1 along the wing rail and N1 along the nose):
  wing rail W1: level up to `wing_drop_start_m`, then falling with `wing_slope_rad` (1:9
                crossing angle times the wheel's tread conicity: the wheel rolls off the wing);
  nose N1:      starting `nose_tip_depth_m` below at the tip and rising with `nose_slope_rad` up to
                the nominal level.
The wheel (radius `wheel_radius_m`) rolls over that envelope; its contact trajectory is the exact
envelope of the rolling circle, which rounds the kink at the transfer over about R x (theta_w +
theta_n) (fe-model findings). The transfer (impact) is where the two profiles cross, about
0.23-0.26 m after the nose tip for the nominal 1:9 crossing (thesis 2.3, 2.4.2, 3.3.2).

States (thesis 5.2.2, 5.3.2, 5.4):
  nominal  : the design geometry;
  type1    : uneven deformation, the nose lowered more than the wing rail (measured D_W 0.8 mm at
             102 mm on W1 and D_N1 3.1 mm at 333 mm on N1); the nose loss tapers off beyond its
             maximum so that the nose rises more steeply where the wheel lands on it;
  type2    : local irregularity in the nose's longitudinal slope beyond about 0.33 m (D_N2): one
             tapered sine period (dip then hump, no net height change) of the nose surface;
  repaired : thesis 5.4.3: wing rail restored, nose even lower than degraded, the local
             irregularity still present but smaller.
Measured profiles: a CSV with columns s_m, wing_height_m, nose_height_m (heights of W1 and N1
relative to nominal, NaN/empty where the profile does not exist), see `load_profile_csv`.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field, fields, replace
from pathlib import Path

import numpy as np

STATES = ('nominal', 'type1', 'type2', 'repaired')
DIRECTIONS = ('facing', 'trailing')
GRID_M = 2.5e-4          # resolution of the profile and trajectory grid


@dataclass(frozen=True)
class Degradation:
    """Height losses (m, positive = lower) added to the nominal profiles."""
    wing_loss_m: float = 0.0          # D_W peak on W1
    wing_loss_at_m: float = 0.102
    wing_loss_half_width_m: float = 0.25
    nose_loss_m: float = 0.0          # D_N1 peak on N1
    nose_loss_at_m: float = 0.333
    nose_loss_start_m: float = 0.0    # loss grows smoothly from here to its peak...
    nose_loss_end_m: float = 0.60     # ...and tapers back to zero here (steeper nose rise)
    irregularity_depth_m: float = 0.0  # D_N2: local wave in the nose slope (one sine period, tapered)
    irregularity_at_m: float = 0.42
    irregularity_length_m: float = 0.04


@dataclass(frozen=True)
class CrossingProfile:
    """Nominal 54E1-1:9 crossing as seen by the wheel, plus a degradation."""
    wing_drop_start_m: float = -0.10
    wing_slope_rad: float = 3.0e-3
    nose_tip_depth_m: float = 2.8e-3
    nose_slope_rad: float = 7.0e-3
    wheel_radius_m: float = 0.46
    transition_m: float = 0.15       # parabolic blend where the wing starts to fall / the nose levels
    degradation: Degradation = field(default_factory=Degradation)

    def validate(self) -> None:
        for obj in (self, self.degradation):
            for f in fields(obj):
                v = getattr(obj, f.name)
                if isinstance(v, Degradation):
                    continue
                if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                    raise ValueError(f'geometry parameter {f.name} must be a finite number, got {v!r}')
        for name in ('wing_slope_rad', 'nose_tip_depth_m', 'nose_slope_rad', 'wheel_radius_m',
                     'transition_m'):
            if getattr(self, name) <= 0:
                raise ValueError(f'geometry parameter {name} must be positive, got {getattr(self, name)!r}')
        d = self.degradation
        for name in ('wing_loss_m', 'nose_loss_m', 'irregularity_depth_m'):
            if getattr(d, name) < 0:
                raise ValueError(f'degradation {name} must be >= 0 (a loss of height), got {getattr(d, name)!r}')
        if not d.nose_loss_start_m < d.nose_loss_at_m < d.nose_loss_end_m:
            raise ValueError('degradation needs nose_loss_start_m < nose_loss_at_m < nose_loss_end_m')
        if d.wing_loss_half_width_m <= 0 or d.irregularity_length_m <= 0:
            raise ValueError('degradation widths must be positive')

    def profiles(self, s_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Heights of W1 (wing rail / closure rail) and N1 (nose; -inf before the tip) at s."""
        s = np.asarray(s_m, dtype=float)
        d = self.degradation
        wing = -self.wing_slope_rad * _ramp(s - self.wing_drop_start_m, self.transition_m)
        u = np.clip((s - d.wing_loss_at_m) / d.wing_loss_half_width_m, -1.0, 1.0)
        wing = wing - d.wing_loss_m * 0.5 * (1 + np.cos(math.pi * u))
        s_level = self.nose_tip_depth_m / self.nose_slope_rad
        nose = -self.nose_tip_depth_m + self.nose_slope_rad * (s - _ramp(s - s_level, self.transition_m))
        rise = np.clip((s - d.nose_loss_start_m) / (d.nose_loss_at_m - d.nose_loss_start_m), 0, 1)
        fall = np.clip((d.nose_loss_end_m - s) / (d.nose_loss_end_m - d.nose_loss_at_m), 0, 1)
        nose = nose - d.nose_loss_m * _smoothstep(np.minimum(rise, fall))
        v = np.clip((s - d.irregularity_at_m) / d.irregularity_length_m + 0.5, 0.0, 1.0)
        nose = nose - d.irregularity_depth_m * np.sin(2 * math.pi * v) * np.sin(math.pi * v)
        nose = np.where(s >= 0.0, nose, -np.inf)
        return wing, nose


def _smoothstep(u: np.ndarray) -> np.ndarray:
    """3u^2 - 2u^3 on [0, 1]: a C1 rise and fall of the nose loss (no extra kinks)."""
    return u * u * (3.0 - 2.0 * u)


def _ramp(u: np.ndarray, length: float) -> np.ndarray:
    """max(u, 0) with the kink replaced by a parabola over `length` (C1): the wing rail's start of
    fall and the nose's reaching full height are gradual, only the transfer is a kink."""
    half = 0.5 * length
    return np.where(u <= -half, 0.0, np.where(u >= half, u, (u + half) ** 2 / (2 * length)))


@dataclass(frozen=True)
class MeasuredProfile:
    """Measured W1/N1 heights relative to nominal (m) on a grid of s (m), thesis Figure 5.7."""
    s_m: np.ndarray
    wing_m: np.ndarray
    nose_m: np.ndarray
    source: str = ''

    def losses_at(self, s_m: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Height changes of W1 and N1 at s (0 outside the measured range)."""
        def interp(values):
            ok = np.isfinite(values)
            if not ok.any():
                return np.zeros_like(s_m)
            return np.interp(s_m, self.s_m[ok], values[ok], left=0.0, right=0.0)
        return interp(self.wing_m), interp(self.nose_m)


def load_profile_csv(path: str | Path) -> MeasuredProfile:
    """Read a measured profile CSV: header `s_m,wing_height_m,nose_height_m` (lines starting with
    '#' are comments), s from the nose tip in the facing direction, heights relative to the nominal
    profile (negative = worn/lowered), empty or NaN where a profile was not measured."""
    path = Path(path)
    rows = []
    with path.open(newline='') as fh:
        reader = csv.reader(line for line in fh if line.strip() and not line.lstrip().startswith('#'))
        header = [h.strip() for h in next(reader, [])]
        if header[:3] != ['s_m', 'wing_height_m', 'nose_height_m']:
            raise ValueError(f'{path}: header must be s_m,wing_height_m,nose_height_m, got {header}')
        for lineno, row in enumerate(reader, start=2):
            try:
                rows.append([float(v) if v.strip() else math.nan for v in row[:3]])
            except ValueError as exc:
                raise ValueError(f'{path}: bad number on data row {lineno}: {row}') from exc
    data = np.array(rows, dtype=float)
    if data.shape[0] < 2 or not np.all(np.isfinite(data[:, 0])) or np.any(np.diff(data[:, 0]) <= 0):
        raise ValueError(f'{path}: need at least two rows with strictly increasing s_m')
    if np.nanmax(np.abs(data[:, 1:])) > 0.05:
        raise ValueError(f'{path}: height changes above 50 mm; heights must be in metres')
    return MeasuredProfile(data[:, 0], data[:, 1], data[:, 2], str(path))


def body_surfaces(geom: CrossingProfile, s_m: np.ndarray,
                  measured: MeasuredProfile | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Running surfaces of the wing rail W1 and the nose N1 (-inf before the tip) at s."""
    wing, nose = geom.profiles(s_m)
    if measured is not None:
        dw, dn = measured.losses_at(s_m)
        wing, nose = wing + dw, np.where(np.isfinite(nose), nose + dn, nose)
    return wing, nose


def _rolling_envelope(surf: np.ndarray, ds: float, r: float) -> np.ndarray:
    """Lowest point of a circle of radius r rolling on the surface sampled every ds."""
    reach = int(math.ceil(0.06 / ds))      # 60 mm either side covers any dip below ~4 mm
    off = np.arange(-reach, reach + 1) * ds
    sag = r - np.sqrt(r ** 2 - off ** 2)   # circle height above its lowest point
    padded = np.pad(surf, reach, mode='edge')
    best = np.full(surf.size, -np.inf)
    for k, sg in enumerate(sag):
        np.maximum(best, padded[k:k + surf.size] - sg, out=best)
    return best


def wheel_trajectories(geom: CrossingProfile, s_m: np.ndarray,
                       measured: MeasuredProfile | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The wheel's contact trajectory over each body alone: (wing rail, nose), the height of the
    wheel's lowest point where it just touches that body (-inf where the body is not under it).

    Their maximum is the trajectory of the wheel on the running surface; where both are close
    (within the Hertz approach) the wheel is in two-point contact (thesis 2.4.2)."""
    s = np.asarray(s_m, dtype=float)
    wing, nose = body_surfaces(geom, s, measured)
    r, ds = geom.wheel_radius_m, s[1] - s[0]
    return _rolling_envelope(wing, ds, r), _rolling_envelope(nose, ds, r)


def transfer_position_m(geom: CrossingProfile, measured: MeasuredProfile | None = None) -> float:
    """Position where the nose profile first rises above the wing rail (facing coordinates)."""
    s = np.arange(0.0, 1.5, GRID_M)
    wing, nose = body_surfaces(geom, s, measured)
    above = np.nonzero(nose >= wing)[0]
    if above.size == 0:
        raise ValueError('the nose never rises above the wing rail: no wheel transfer in 0..1.5 m')
    return float(s[above[0]])


def state_geometry(state: str, base: CrossingProfile, states_params: dict) -> CrossingProfile:
    """Geometry of a named state: the base geometry with that state's degradation."""
    if state not in STATES:
        raise ValueError(f'unknown crossing state {state!r}; expected one of {", ".join(STATES)}')
    deg = states_params.get(state, {})
    return replace(base, degradation=replace(Degradation(), **deg))
