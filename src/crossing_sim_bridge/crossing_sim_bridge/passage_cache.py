"""Crossing passages for a route: the reduced FE model (`synthesis.synthesize_passage`) or an
external FE file (`fe_import`), cached in memory for one run and on disk across runs.

A passage takes seconds to synthesize, and a route repeats the same (state, speed, direction)
many times, so results are kept under `cache_dir` (default ``~/.cache/aba-crossing/passages``)
keyed by a hash of the arguments and of the model's source code: editing the model invalidates
its cache entries by itself.
"""
from __future__ import annotations

import hashlib
import math
import json
import os
import warnings
from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import numpy as np
from scipy import signal

from .scenario import CrossingSpec, SynthesisSpec

#: modules whose source defines the synthesized passage (the model "version" of the cache key)
MODEL_MODULES = ('synthesis', 'fe_model', 'track', 'contact', 'geometry', 'crossing_modes', 'fe_import')
DEFAULT_CACHE_DIR = Path('~/.cache/aba-crossing/passages')


@dataclass(frozen=True)
class SynthesizedPassage:
    """One wheel's synthesized ABA over a crossing, at the stream's sample rate."""

    aba_mps2: np.ndarray            # float32 [m/s^2]
    wheel_position_m: np.ndarray    # wheel position relative to the nose tip, per sample [m]
    impact_index: int               # sample of the impact: the FE model's peak contact force where the
    #                                 wheel lands on the nose (facing) or wing rail (trailing); the truth
    peak_force_n: float
    speed_mps: float                # speed of the passage itself (synthesis, or the FE file's)
    direction: str                  # facing | trailing

    @property
    def impact_position_m(self) -> float:
        return float(self.wheel_position_m[self.impact_index])


def model_version() -> str:
    """Hash of the model's source files (missing ones count as absent)."""
    here = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for name in MODEL_MODULES:
        f = here / f'{name}.py'
        h.update(name.encode())
        h.update(f.read_bytes() if f.is_file() else b'-')
    return h.hexdigest()[:16]


def _file_hash(path: str) -> str:
    h = hashlib.sha256()
    with open(path, 'rb') as f:
        for chunk in iter(lambda: f.read(1 << 20), b''):
            h.update(chunk)
    return h.hexdigest()


def _resampled(aba: np.ndarray, pos: np.ndarray, impact: int, fs_in: float, fs_out: float
               ) -> tuple[np.ndarray, np.ndarray, int]:
    """Bring a passage to the stream rate (polyphase, anti-aliased); positions interpolated."""
    if abs(fs_in - fs_out) < 1e-9 * fs_out:
        return aba, pos, impact
    ratio = Fraction(fs_out / fs_in).limit_denominator(1000)
    out = signal.resample_poly(aba.astype(np.float64), ratio.numerator, ratio.denominator)
    t_out = np.arange(out.size) / fs_out
    pos_out = np.interp(t_out, np.arange(pos.size) / fs_in, pos)
    return out.astype(np.float32), pos_out, int(round(impact * fs_out / fs_in))


def _import_fe(spec: CrossingSpec):
    """An external FE result (`fe_import`): CSV, or LS-DYNA nodout with `fe_options` node, axis,
    length_unit_m, time_unit_s, sign. Returns (PassageResult, impact position from the nose tip
    when the file cannot place it, else None); `fe_options.impact_position_m` gives that
    position (default 0: the impact at the nose tip)."""
    from . import fe_import
    opts = dict(spec.fe_options)
    fmt = opts.pop('format', 'csv' if spec.fe_file.lower().endswith('.csv') else 'nodout')
    impact_m = float(opts.pop('impact_position_m', 0.0))
    try:
        if fmt == 'csv':
            if opts:
                raise ValueError(f'unknown fe_options for a CSV file: {sorted(opts)}')
            result = fe_import.read_csv(spec.fe_file)
        elif fmt == 'nodout':
            result = fe_import.read_nodout(spec.fe_file, **opts)
        else:
            raise ValueError(f'fe_options.format must be csv or nodout, got {fmt!r}')
    except TypeError as exc:       # missing or unknown keyword for the importer
        raise ValueError(f'crossing {spec.id!r}: fe_options do not fit the {fmt} importer: {exc}') from None
    except ValueError as exc:
        raise ValueError(f'crossing {spec.id!r}: {exc}') from None
    pos = np.asarray(result.wheel_position_m, dtype=float)
    return result, (None if np.isfinite(pos[result.impact_index]) else impact_m)


class PassageSource:
    """Gives the `SynthesizedPassage` of a crossing spec at a speed; one synthesis per distinct key."""

    def __init__(self, fs_hz: float, cache_dir: str | Path | None = None, use_disk: bool = True) -> None:
        self.fs_hz = float(fs_hz)
        self.cache_dir = Path(os.path.expanduser(str(cache_dir or DEFAULT_CACHE_DIR)))
        self.use_disk = use_disk
        self._memory: dict[str, SynthesizedPassage] = {}
        self._version = model_version()
        self.synthesized = 0        # passages computed by this source (not found in a cache)

    def key(self, spec: CrossingSpec, speed_mps: float, synthesis: SynthesisSpec) -> dict:
        source = ({'fe_file': _file_hash(spec.fe_file), 'fe_options': spec.fe_options} if spec.fe_file
                  else {'state': spec.state})
        return {'model': self._version, 'fs_hz': self.fs_hz, 'speed_mps': round(speed_mps, 6),
                'direction': spec.orientation, 'before_m': synthesis.before_m,
                'after_m': synthesis.after_m, **source}

    def get(self, spec: CrossingSpec, speed_mps: float, synthesis: SynthesisSpec) -> SynthesizedPassage:
        key = self.key(spec, speed_mps, synthesis)
        digest = hashlib.sha256(json.dumps(key, sort_keys=True).encode()).hexdigest()[:32]
        if digest in self._memory:
            return self._memory[digest]
        path = self.cache_dir / f'{digest}.npz'
        passage = self._load(path) if self.use_disk else None
        if passage is None:
            passage = self._compute(spec, speed_mps, synthesis)
            self.synthesized += 1
            if self.use_disk:
                self._store(path, passage, key)
        self._memory[digest] = passage
        return passage

    def _compute(self, spec: CrossingSpec, speed_mps: float, synthesis: SynthesisSpec) -> SynthesizedPassage:
        if spec.fe_file:
            result, impact_m = _import_fe(spec)
            speed = float(result.speed_mps) if math.isfinite(result.speed_mps) else float(speed_mps)
        else:
            from .synthesis import synthesize_passage
            result = synthesize_passage(spec.state, speed_mps, spec.orientation,
                                        before_m=synthesis.before_m, after_m=synthesis.after_m)
            impact_m, speed = None, float(speed_mps)
        aba = np.asarray(result.aba_mps2, dtype=np.float32)
        pos = np.asarray(result.wheel_position_m, dtype=np.float64)
        impact = int(result.impact_index)
        if impact_m is not None:   # FE file without nose time: positions from the given impact position
            pos = impact_m + (np.arange(aba.size) - impact) * speed / float(result.fs_hz)
        aba, pos, impact = _resampled(aba, pos, impact, float(result.fs_hz), self.fs_hz)
        peak = float(result.peak_force_n)
        return SynthesizedPassage(aba_mps2=aba, wheel_position_m=pos, impact_index=impact,
                       peak_force_n=peak if math.isfinite(peak) else 0.0, speed_mps=speed,
                       direction=spec.orientation)

    @staticmethod
    def _load(path: Path) -> SynthesizedPassage | None:
        try:
            with np.load(path, allow_pickle=False) as z:
                return SynthesizedPassage(aba_mps2=z['aba_mps2'].astype(np.float32),
                                          wheel_position_m=z['wheel_position_m'],
                                          impact_index=int(z['impact_index']), peak_force_n=float(z['peak_force_n']),
                                          speed_mps=float(z['speed_mps']), direction=str(z['direction']))
        except (OSError, KeyError, ValueError):
            return None          # absent or unreadable: synthesize again

    @staticmethod
    def _store(path: Path, p: SynthesizedPassage, key: dict) -> None:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix(f'.{os.getpid()}.tmp.npz')
            np.savez(tmp, aba_mps2=p.aba_mps2, wheel_position_m=p.wheel_position_m,
                     impact_index=p.impact_index, peak_force_n=p.peak_force_n, speed_mps=p.speed_mps,
                     direction=p.direction, key=json.dumps(key, sort_keys=True))
            os.replace(tmp, path)
        except OSError as exc:   # a read-only cache only costs time
            warnings.warn(f'passage cache {path.parent} not writable ({exc}); synthesizing each run', stacklevel=2)
