"""Calibration of gamma (thesis eq. 5.3) per crossing type, direction and wheel, with a speed model.

gamma is the raw SAWP[band1] at the impact of a nominal passage. It depends on the crossing type,
the direction (facing/trailing, thesis 4.3.2) and the wheel (leading/rear, thesis 4.3.3), and grows
with speed (thesis 4.3.1-4.3.2: 28 -> 36 km/h raised band-1 energy by 54-60 % facing and 127-165 %
trailing, i.e. power-law exponents of about 1.7-1.9 and 3.3-3.9). Model per key:

    gamma(v) = gamma_ref (v / v_ref)^exponent,

fitted by least squares on log(gamma) vs log(v); v_ref is the geometric mean of the reference
speeds. References at a single speed give exponent 0 (no speed dependence can be inferred) and,
like every model, are only used inside the speed range of their references widened by
`speed_tolerance` (default 5 %). Outside it the lookup state is 'out_of_range' and gamma is the
extrapolated model value, which callers must flag (CrossingAssessment.CALIBRATION_OUT_OF_RANGE).
An unknown, non-finite or non-positive speed is 'out_of_range' with gamma None.
An unknown (type, direction, wheel) is 'missing' with gamma None: such a passage is reported
"not calibrated", never assessed against a guess.

File: YAML, human-readable, versioned (`format: crossing_detector.calibration`, `version: 1`), it
also records the detector configuration the gammas were computed with.
"""
from __future__ import annotations

import math
import numbers
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable

import numpy as np
import yaml

from .assess import DetectorConfig
from .sawp import is_finite_number, require_gamma, require_positive
from .passage import DIRECTIONS, WHEELS

FORMAT = 'crossing_detector.calibration'
VERSION = 1
DEFAULT_SPEED_TOLERANCE = 0.05


@dataclass(frozen=True)
class ReferenceSample:
    """One nominal passage: raw SAWP[band1] at its impact (gamma) and its speed."""
    crossing_type: str
    direction: str
    wheel: str
    speed_mps: float
    gamma: float
    band2: float | None = None        # raw SAWP[band2] at the same impact (None: not measured)

    def __post_init__(self) -> None:
        _check_key(self.crossing_type, self.direction, self.wheel)
        for name in ('speed_mps', 'gamma') + (('band2',) if self.band2 is not None else ()):
            object.__setattr__(self, name, require_positive(f'reference {name}', getattr(self, name)))


@dataclass(frozen=True)
class CalibrationLookup:
    gamma: float | None
    state: str                        # 'ok' | 'missing' | 'out_of_range'


@dataclass(frozen=True)
class SpeedModel:
    """gamma(v) = gamma_ref (v / speed_ref_mps)^exponent on [speed_min_mps, speed_max_mps]."""
    gamma_ref: float
    speed_ref_mps: float
    exponent: float
    speed_min_mps: float
    speed_max_mps: float
    n_references: int
    log_rms: float                    # rms residual of log(gamma): the model's scatter
    # nominal SAWP[band2] / gamma(v) at the impact: geometric mean and rms of its log over the
    # references (None for files made before issue 15 or without band-2 references)
    band2_ratio: float | None = None
    band2_log_rms: float | None = None

    def gamma(self, speed_mps: float) -> float:
        return self.gamma_ref * (speed_mps / self.speed_ref_mps) ** self.exponent

    @property
    def dof(self) -> int:
        """Residual degrees of freedom of the log-gamma fit (2 parameters, 1 at one speed)."""
        return self.n_references - (2 if self.speed_max_mps > self.speed_min_mps else 1)


#: SpeedModel fields a calibration file may leave out (files of version 1 before issue 15)
OPTIONAL_FIELDS = ('band2_ratio', 'band2_log_rms')


def _check_key(crossing_type, direction, wheel) -> None:
    if not isinstance(crossing_type, str) or not crossing_type.strip():
        raise ValueError(f'crossing type must be a non-empty string, got {crossing_type!r}')
    if direction not in DIRECTIONS:
        raise ValueError(f'direction must be one of {DIRECTIONS}, got {direction!r}')
    if wheel not in WHEELS:
        raise ValueError(f'wheel must be one of {WHEELS}, got {wheel!r}')


def _fit_model(speeds: np.ndarray, gammas: np.ndarray, band2: np.ndarray | None = None) -> SpeedModel:
    """Least squares on log gamma vs log speed; band 2 as its ratio to the fitted gamma(v)."""
    lv, lg = np.log(speeds), np.log(gammas)
    lv_ref = float(lv.mean())
    if np.ptp(lv) > 1e-9:
        exponent, intercept = np.polyfit(lv - lv_ref, lg, 1)
    else:
        exponent, intercept = 0.0, float(lg.mean())
    model_lg = intercept + exponent * (lv - lv_ref)
    resid = lg - model_lg
    ratio = rms2 = None
    if band2 is not None:
        lr = np.log(band2) - model_lg
        ratio, rms2 = float(math.exp(lr.mean())), float(np.sqrt(np.mean((lr - lr.mean()) ** 2)))
    return SpeedModel(gamma_ref=float(math.exp(intercept)), speed_ref_mps=float(math.exp(lv_ref)),
                      exponent=float(exponent), speed_min_mps=float(speeds.min()),
                      speed_max_mps=float(speeds.max()), n_references=int(speeds.size),
                      log_rms=float(np.sqrt(np.mean(resid ** 2))), band2_ratio=ratio, band2_log_rms=rms2)


class Calibration:
    """Speed models of gamma per (crossing_type, direction, wheel)."""

    def __init__(self, models: dict[tuple[str, str, str], SpeedModel], config: DetectorConfig,
                 speed_tolerance: float = DEFAULT_SPEED_TOLERANCE) -> None:
        if not (is_finite_number(speed_tolerance) and 0 <= speed_tolerance < 1):
            raise ValueError(f'speed_tolerance must be in [0, 1), got {speed_tolerance!r}')
        self.models = dict(models)
        self.config = config
        self.speed_tolerance = float(speed_tolerance)

    @classmethod
    def fit(cls, samples: Iterable[ReferenceSample], config: DetectorConfig,
            speed_tolerance: float = DEFAULT_SPEED_TOLERANCE) -> Calibration:
        groups: dict[tuple[str, str, str], list[ReferenceSample]] = defaultdict(list)
        for s in samples:
            if not isinstance(s, ReferenceSample):
                raise ValueError(f'calibration needs ReferenceSample items, got {type(s).__name__}')
            groups[(s.crossing_type, s.direction, s.wheel)].append(s)
        if not groups:
            raise ValueError('calibration needs at least one nominal reference passage')
        models = {k: _fit_model(np.array([s.speed_mps for s in v]), np.array([s.gamma for s in v]),
                                None if any(s.band2 is None for s in v) else np.array([s.band2 for s in v]))
                  for k, v in groups.items()}
        return cls(models, config, speed_tolerance)

    def lookup(self, crossing_type: str, direction: str, wheel: str, speed_mps: float) -> CalibrationLookup:
        model = self.models.get((crossing_type, direction, wheel))
        if model is None:
            return CalibrationLookup(None, 'missing')
        if not is_finite_number(speed_mps) or speed_mps <= 0:     # unknown speed: no model value
            if not isinstance(speed_mps, numbers.Real) or isinstance(speed_mps, bool):
                raise ValueError(f'speed must be a number [m/s], got {speed_mps!r}')
            return CalibrationLookup(None, 'out_of_range')
        tol = self.speed_tolerance
        inside = model.speed_min_mps * (1 - tol) <= speed_mps <= model.speed_max_mps * (1 + tol)
        return CalibrationLookup(model.gamma(speed_mps), 'ok' if inside else 'out_of_range')

    def check_config(self, config: DetectorConfig) -> None:
        """gamma is only meaningful with the bands and dj it was computed with."""
        for name in ('band1_hz', 'dj'):
            if getattr(config, name) != getattr(self.config, name):
                raise ValueError(f'calibration was made with {name}={getattr(self.config, name)}, '
                                 f'detector uses {getattr(config, name)}')

    # ---- file -------------------------------------------------------------------------------
    def to_dict(self) -> dict:
        return {
            'format': FORMAT, 'version': VERSION,
            'detector': self.config.to_dict(),
            'speed_tolerance': self.speed_tolerance,
            'model': 'gamma = gamma_ref * (speed_mps / speed_ref_mps) ** exponent',
            'entries': [{'crossing_type': k[0], 'direction': k[1], 'wheel': k[2],
                         **{f: getattr(m, f) for f in SpeedModel.__dataclass_fields__
                            if getattr(m, f) is not None or f not in OPTIONAL_FIELDS}}
                        for k, m in sorted(self.models.items())],
        }

    def save(self, path) -> None:
        Path(path).write_text(yaml.safe_dump(self.to_dict(), sort_keys=False))

    @classmethod
    def load(cls, path) -> Calibration:
        path = Path(path)
        try:
            data = yaml.safe_load(path.read_text())
        except OSError as e:
            raise ValueError(f'calibration {path}: cannot read ({e.strerror})') from None
        except yaml.YAMLError as e:
            raise ValueError(f'calibration {path}: not valid YAML ({str(e).splitlines()[0]})') from None
        return cls.from_dict(data, str(path))

    @classmethod
    def from_dict(cls, data, where: str = 'calibration') -> Calibration:
        if not isinstance(data, dict) or data.get('format') != FORMAT:
            raise ValueError(f'{where}: not a calibration file (expected format: {FORMAT})')
        if data.get('version') != VERSION:
            raise ValueError(f'{where}: unsupported version {data.get("version")!r} (this tool reads {VERSION})')
        for key in ('detector', 'entries'):
            if key not in data:
                raise ValueError(f'{where}: missing {key!r}')
        try:
            config = DetectorConfig.from_dict(data['detector'])
        except (TypeError, ValueError) as e:
            raise ValueError(f'{where}: detector: {e}') from None
        if not isinstance(data['entries'], list):
            raise ValueError(f'{where}: entries must be a list')
        models: dict[tuple[str, str, str], SpeedModel] = {}
        fields = list(SpeedModel.__dataclass_fields__)
        for i, entry in enumerate(data['entries']):
            if not isinstance(entry, dict):
                raise ValueError(f'{where}: entries[{i}] must be a mapping')
            missing = [f for f in ['crossing_type', 'direction', 'wheel', *fields]
                       if f not in entry and f not in OPTIONAL_FIELDS]
            if missing:
                raise ValueError(f'{where}: entries[{i}] missing {missing}')
            try:
                _check_key(entry['crossing_type'], entry['direction'], entry['wheel'])
                vals = {f: entry[f] for f in fields if entry.get(f) is not None or f not in OPTIONAL_FIELDS}
                for f, v in vals.items():
                    if not is_finite_number(v):
                        raise ValueError(f'{f} must be a finite number, got {v!r}')
                if not (vals['gamma_ref'] > 0 and vals['speed_ref_mps'] > 0
                        and 0 < vals['speed_min_mps'] <= vals['speed_max_mps']):
                    raise ValueError('gamma_ref, speeds must be positive and speed_min <= speed_max')
                require_gamma('gamma_ref', vals['gamma_ref'])
            except ValueError as err:
                raise ValueError(f'{where}: entries[{i}]: {err}') from None
            model_key = (entry['crossing_type'], entry['direction'], entry['wheel'])
            if model_key in models:
                raise ValueError(f'{where}: entries[{i}] duplicates {model_key}')
            vals['n_references'] = int(vals['n_references'])
            models[model_key] = SpeedModel(**vals)
        try:
            return cls(models, config, data.get('speed_tolerance', DEFAULT_SPEED_TOLERANCE))
        except ValueError as err:
            raise ValueError(f'{where}: {err}') from None
