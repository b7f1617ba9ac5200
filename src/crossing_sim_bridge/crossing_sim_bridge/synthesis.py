"""Synthesize one wheel passage over a crossing with the reduced FE model (the public API).

    from crossing_sim_bridge.synthesis import synthesize_passage
    r = synthesize_passage('type1', 10.0, 'facing')      # r.aba_mps2: float32 at 25.6 kHz

Deterministic: the same arguments give bit-identical output. Parameters are a nested dict with
the sections of `config/fe_model.yaml` (`DEFAULT_PARAMS`); a partial dict overrides the defaults,
unknown keys or wrong types raise ValueError. The model is computed at `numerics.oversample` x
25.6 kHz and resampled to 25.6 kHz with scipy.signal.resample_poly (anti-aliasing FIR).
"""
from __future__ import annotations

import copy
import functools
import math
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np
import scipy.signal as ss
import yaml

from .contact import hertz_constant_from_patch
from .crossing_modes import CrossingModes
from .fe_model import SimResult, VehicleParams, simulate
from .geometry import (DIRECTIONS, GRID_M, STATES, CrossingProfile, load_profile_csv,
                       state_geometry, transfer_position_m, wheel_trajectories)
from .track import TrackParams, track_modes

__all__ = ['STATES', 'DIRECTIONS', 'FS_HZ', 'DEFAULT_PARAMS', 'PassageResult', 'synthesize_passage',
           'merge_params', 'load_params_file']

FS_HZ = 25600.0
#: where the landing's contact-force peak is searched around the wheel transfer (running direction)
#: [m]: it lags the transfer by 0-0.04 m at 1-40 m/s; a nose-slope irregularity (type 2 at 0.37 m,
#: repaired at 0.48 m: >= 0.11 m beyond the transfer, thesis 5.2.2 "beyond ~0.33 m") is not the
#: landing, even where its force is larger (a few m/s: before issue 16 the truth took it then)
LANDING_SPAN_M = (0.05, 0.08)


def _dataclass_defaults(cls, skip=()) -> dict:
    out = {}
    for f in fields(cls):
        if f.name in skip:
            continue
        v = getattr(cls(), f.name)
        out[f.name] = list(v) if isinstance(v, tuple) else v
    return out


DEFAULT_PARAMS: dict = {
    'track': _dataclass_defaults(TrackParams),
    'vehicle': _dataclass_defaults(VehicleParams),
    # each body's Hertz constant from its contact patch in the thesis's 3-D model (Table 2.1):
    # wing rail at t2 (74.9 kN, semi-axes 9.0 x 3.3 mm), nose at t4 (167.1 kN, 12.6 x 3.0 mm)
    'contact': {'wing_patch_force_n': 74.9e3, 'wing_patch_semi_axes_m': [9.0e-3, 3.3e-3],
                'nose_patch_force_n': 167.1e3, 'nose_patch_semi_axes_m': [12.6e-3, 3.0e-3]},
    'geometry': _dataclass_defaults(CrossingProfile, skip=('degradation',)),
    # degradations per state (thesis 5.2.2 Figure 5.7, 5.4.3 Figure 5.13); see geometry.py
    'states': {
        'nominal': {},
        'type1': {'wing_loss_m': 0.8e-3, 'wing_loss_half_width_m': 0.203, 'nose_loss_m': 0.595e-3,
                  'nose_loss_at_m': 0.235, 'nose_loss_end_m': 0.335},
        'type2': {'irregularity_depth_m': 0.023e-3, 'irregularity_length_m': 0.018,
                  'irregularity_at_m': 0.37},
        'repaired': {'wing_loss_m': 0.0, 'nose_loss_m': 0.85e-3, 'nose_loss_at_m': 0.22,
                     'nose_loss_end_m': 0.50, 'irregularity_depth_m': 0.028e-3,
                     'irregularity_length_m': 0.018, 'irregularity_at_m': 0.48},
    },
    'crossing_modes': _dataclass_defaults(CrossingModes),
    'numerics': {'oversample': 2, 'lead_in_m': 1.2},
    'profile_csv': '',          # measured W1/N1 profile (CSV) applied on top of the state
}


@dataclass
class PassageResult:
    fs_hz: float                  # 25600.0
    aba_mps2: np.ndarray          # vertical ABA at the axle box, float32, upward positive
    contact_force_n: np.ndarray   # normal contact force, float32, same samples
    wheel_position_m: np.ndarray  # wheel position from the nose tip, running direction positive
    # the impact (the truth the detector's origin is scored on): the sample of the peak contact
    # force where the wheel lands (`LANDING_SPAN_M` around the transfer) on the nose (facing) or on the wing
    # rail (trailing, thesis 4.3.2); its time is impact_index / fs_hz, its place impact_position_m
    impact_index: int
    nose_index: int               # sample where the wheel passes the nose tip
    peak_force_n: float
    static_load_n: float
    state: str
    speed_mps: float
    direction: str                # 'facing' | 'trailing'
    impact_position_m: float = 0.0  # wheel position at the impact (running direction)
    impact_rail: str = ''           # body the wheel lands on: 'nose' facing, 'wing_rail' trailing ('' unknown)

    def truth(self) -> dict:
        """JSON-able truth, as `crossing-sim passage` writes beside the .npy."""
        return {
            'fs_hz': float(self.fs_hz),
            'n_samples': int(self.aba_mps2.size),
            'impact_index': int(self.impact_index),
            'nose_index': int(self.nose_index),
            'impact_position_m': float(self.impact_position_m),
            'impact_time_s': float(self.impact_index / self.fs_hz),
            'impact_rail': self.impact_rail,
            'peak_contact_force_n': float(self.peak_force_n),
            'static_load_n': float(self.static_load_n),
            'state': self.state,
            'speed_mps': float(self.speed_mps),
            'speed_kmh': float(self.speed_mps * 3.6),
            'direction': self.direction,
            'units': 'm/s^2',
            'axis': 'vertical, upward positive',
            'source': 'crossing_sim_bridge reduced FE model',
        }


def merge_params(overrides: dict | None) -> dict:
    """Defaults deep-merged with overrides; unknown keys and type mismatches raise ValueError."""
    out = copy.deepcopy(DEFAULT_PARAMS)
    if overrides is None:
        return out
    if not isinstance(overrides, dict):
        raise ValueError(f'params must be a mapping, got {type(overrides).__name__}')
    _merge(out, overrides, '')
    return out


def _merge(base: dict, over: dict, path: str) -> None:
    for key, val in over.items():
        where = f'{path}{key}'
        if key not in base:
            raise ValueError(f'unknown model parameter {where!r}')
        ref = base[key]
        if isinstance(ref, dict):
            if not isinstance(val, dict):
                raise ValueError(f'model parameter {where!r} must be a mapping')
            if path == 'states.':
                _check_degradation(val, where)
                ref.update(val)
            else:
                _merge(ref, val, where + '.')
            continue
        base[key] = _checked_value(ref, val, where)


def _checked_value(ref, val, where: str):
    if isinstance(ref, bool) or isinstance(val, bool):
        raise ValueError(f'model parameter {where!r}: booleans are not accepted')
    if isinstance(ref, int):
        if not isinstance(val, int):
            raise ValueError(f'model parameter {where!r} must be an integer, got {val!r}')
        return val
    if isinstance(ref, float):
        if not isinstance(val, (int, float)) or not math.isfinite(val):
            raise ValueError(f'model parameter {where!r} must be a finite number, got {val!r}')
        return float(val)
    if isinstance(ref, list):
        if not isinstance(val, (list, tuple)) or not all(
                isinstance(v, (int, float)) and not isinstance(v, bool) for v in val):
            raise ValueError(f'model parameter {where!r} must be a list of numbers, got {val!r}')
        return [float(v) for v in val]
    if isinstance(ref, str):
        if not isinstance(val, str):
            raise ValueError(f'model parameter {where!r} must be a string, got {val!r}')
        return val
    raise ValueError(f'model parameter {where!r} has an unsupported type')


def _check_degradation(val: dict, where: str) -> None:
    from .geometry import Degradation
    known = {f.name: getattr(Degradation(), f.name) for f in fields(Degradation)}
    for k, v in val.items():
        if k not in known:
            raise ValueError(f'unknown degradation parameter {where}.{k}')
        _checked_value(known[k], v, f'{where}.{k}')


def load_params_file(path: str | Path) -> dict:
    """Read a YAML override file (same layout as config/fe_model.yaml)."""
    path = Path(path)
    with path.open() as fh:
        data = yaml.safe_load(fh) or {}
    if not isinstance(data, dict):
        raise ValueError(f'{path}: a YAML mapping is expected')
    return data


@functools.lru_cache(maxsize=8)
def _trajectory(geom: CrossingProfile, profile_csv: str
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray, float]:
    measured = load_profile_csv(profile_csv) if profile_csv else None
    s = np.arange(-30.0, 30.0 + GRID_M / 2, GRID_M)
    h_wing, h_nose = wheel_trajectories(geom, s, measured)
    return s, h_wing, h_nose, transfer_position_m(geom, measured)


def contact_constants(contact: dict) -> tuple[float, float]:
    """Hertz constants (wing rail, nose) [N/m^1.5] from the `contact` parameter section."""
    out = []
    for body in ('wing', 'nose'):
        axes = contact[f'{body}_patch_semi_axes_m']
        if len(axes) != 2:
            raise ValueError(f'contact.{body}_patch_semi_axes_m must be [rolling, lateral] in metres')
        out.append(hertz_constant_from_patch(contact[f'{body}_patch_force_n'], axes[0], axes[1]))
    return out[0], out[1]


def synthesize_passage(state: str, speed_mps: float, direction: str, params: dict | None = None,
                       before_m: float = 2.0, after_m: float = 2.0) -> PassageResult:
    """One wheel passage from before_m ahead of the nose tip to after_m beyond it (running direction).

    state in STATES; direction 'facing' (closure rail -> nose, impact on the nose) or 'trailing'
    (nose -> wing rail, impact on the wing rail ahead of the nose tip in running terms).
    """
    if state not in STATES:
        raise ValueError(f'unknown crossing state {state!r}; expected one of {", ".join(STATES)}')
    if direction not in DIRECTIONS:
        raise ValueError(f'unknown direction {direction!r}; expected facing or trailing')
    if isinstance(speed_mps, bool) or not isinstance(speed_mps, (int, float)) \
            or not math.isfinite(speed_mps) or speed_mps <= 0:
        raise ValueError(f'speed_mps must be a positive number, got {speed_mps!r}')
    if speed_mps > 60.0:
        raise ValueError(f'speed_mps {speed_mps} is beyond the model range (<= 60 m/s)')
    for name, v in (('before_m', before_m), ('after_m', after_m)):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v < 0.5:
            raise ValueError(f'{name} must be a number >= 0.5 m, got {v!r}')
    prm = merge_params(params)
    tp = TrackParams(**prm['track'])
    tp.validate()
    vehicle = VehicleParams(**prm['vehicle'])
    vehicle.validate()
    cm_args: dict[str, Any] = {k: tuple(v) if isinstance(v, list) else v for k, v in prm['crossing_modes'].items()}
    cm = CrossingModes(**cm_args)
    cm.validate()
    base = CrossingProfile(**prm['geometry'])
    geom = state_geometry(state, base, prm['states'])
    geom.validate()
    c_wing, c_nose = contact_constants(prm['contact'])
    num = prm['numerics']
    if not 1 <= num['oversample'] <= 8:
        raise ValueError('numerics.oversample must be an integer in 1..8')
    if num['lead_in_m'] < 0.3:
        raise ValueError('numerics.lead_in_m must be >= 0.3 m (start-up transient)')
    s_grid, h_wing, h_nose, transfer_m = _trajectory(geom, prm['profile_csv'])
    modes = track_modes(tp)
    fs_sim = FS_HZ * num['oversample']
    sim = simulate(modes, vehicle, cm, c_wing, c_nose, s_grid, h_wing, h_nose, float(speed_mps), direction,
                   -float(before_m), float(after_m), float(num['lead_in_m']), fs_sim)
    return _to_output(sim, num['oversample'], state, float(speed_mps), direction, vehicle, transfer_m)


def _to_output(sim: SimResult, oversample: int, state: str, speed_mps: float, direction: str,
               vehicle: VehicleParams, transfer_m: float) -> PassageResult:
    if oversample > 1:
        aba = ss.resample_poly(sim.wheel_accel_mps2, 1, oversample)
        force = ss.resample_poly(sim.contact_force_n, 1, oversample)
    else:
        aba, force = sim.wheel_accel_mps2, sim.contact_force_n
    pos = sim.running_m[::oversample][:aba.size]
    aba, force = aba[:pos.size], force[:pos.size]
    nose_index = int(np.argmin(np.abs(pos)))
    # the impact: the largest contact force where the wheel lands, from LANDING_SPAN_M[0] before the
    # wing-to-nose transfer to LANDING_SPAN_M[1] after it (running direction)
    s_transfer = transfer_m if direction == 'facing' else -transfer_m
    near = np.nonzero((pos >= s_transfer - LANDING_SPAN_M[0]) & (pos <= s_transfer + LANDING_SPAN_M[1]))[0]
    if near.size == 0:
        raise ValueError('the passage window does not contain the wheel transfer')
    impact_index = int(near[np.argmax(force[near])])
    return PassageResult(
        fs_hz=FS_HZ, aba_mps2=aba.astype(np.float32), contact_force_n=force.astype(np.float32),
        wheel_position_m=pos.astype(np.float64), impact_index=impact_index, nose_index=nose_index,
        peak_force_n=float(force[impact_index]), static_load_n=float(vehicle.static_load_n),
        state=state, speed_mps=speed_mps, direction=direction,
        impact_position_m=float(pos[impact_index]),
        impact_rail='nose' if direction == 'facing' else 'wing_rail')
