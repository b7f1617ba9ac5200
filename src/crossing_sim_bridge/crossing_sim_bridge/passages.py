"""Crossing passages for a route: the reduced FE model (`synthesis.synthesize_passage`) or an
external FE file (`fe_import`), cached in memory for one run and on disk across runs.

A passage takes seconds to synthesize, and a route repeats the same (state, speed, direction)
many times, so results are kept under `cache_dir` (default ``~/.cache/aba-crossing/passages``)
keyed by a hash of the arguments and of the model's source code: editing the model invalidates
its cache entries by itself.
"""
from __future__ import annotations

import hashlib
import json
import os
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
class Passage:
    """One wheel's synthesized ABA over a crossing, at the stream's sample rate."""

    aba_mps2: np.ndarray            # float32 [m/s^2]
    wheel_position_m: np.ndarray    # wheel position relative to the nose tip, per sample [m]
    impact_index: int               # sample of the wheel-crossing impact
    peak_force_n: float
    speed_mps: float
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


class PassageSource:
    """Gives the `Passage` of a crossing spec at a speed; one synthesis per distinct key."""

    def __init__(self, fs_hz: float, cache_dir: str | Path | None = None, use_disk: bool = True) -> None:
        self.fs_hz = float(fs_hz)
        self.cache_dir = Path(os.path.expanduser(str(cache_dir or DEFAULT_CACHE_DIR)))
        self.use_disk = use_disk
        self._memory: dict[str, Passage] = {}
        self._version = model_version()
        self.synthesized = 0        # passages computed by this source (not found in a cache)

    def key(self, spec: CrossingSpec, speed_mps: float, synthesis: SynthesisSpec) -> dict:
        source = ({'fe_file': _file_hash(spec.fe_file), 'fe_options': spec.fe_options} if spec.fe_file
                  else {'state': spec.state})
        return {'model': self._version, 'fs_hz': self.fs_hz, 'speed_mps': round(speed_mps, 6),
                'direction': spec.orientation, 'before_m': synthesis.before_m,
                'after_m': synthesis.after_m, **source}

    def get(self, spec: CrossingSpec, speed_mps: float, synthesis: SynthesisSpec) -> Passage:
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

    def _compute(self, spec: CrossingSpec, speed_mps: float, synthesis: SynthesisSpec) -> Passage:
        if spec.fe_file:
            from .fe_import import import_passage
            result = import_passage(spec.fe_file, speed_mps=speed_mps, direction=spec.orientation,
                                    **spec.fe_options)
        else:
            from .synthesis import synthesize_passage
            result = synthesize_passage(spec.state, speed_mps, spec.orientation,
                                        before_m=synthesis.before_m, after_m=synthesis.after_m)
        aba, pos, impact = _resampled(np.asarray(result.aba_mps2, dtype=np.float32),
                                      np.asarray(result.wheel_position_m, dtype=np.float64),
                                      int(result.impact_index), float(result.fs_hz), self.fs_hz)
        return Passage(aba_mps2=aba, wheel_position_m=pos, impact_index=impact,
                       peak_force_n=float(result.peak_force_n), speed_mps=float(speed_mps),
                       direction=spec.orientation)

    @staticmethod
    def _load(path: Path) -> Passage | None:
        try:
            with np.load(path, allow_pickle=False) as z:
                return Passage(aba_mps2=z['aba_mps2'].astype(np.float32), wheel_position_m=z['wheel_position_m'],
                               impact_index=int(z['impact_index']), peak_force_n=float(z['peak_force_n']),
                               speed_mps=float(z['speed_mps']), direction=str(z['direction']))
        except (OSError, KeyError, ValueError):
            return None          # absent or unreadable: synthesize again

    @staticmethod
    def _store(path: Path, p: Passage, key: dict) -> None:
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix(f'.{os.getpid()}.tmp.npz')
            np.savez(tmp, aba_mps2=p.aba_mps2, wheel_position_m=p.wheel_position_m,
                     impact_index=p.impact_index, peak_force_n=p.peak_force_n, speed_mps=p.speed_mps,
                     direction=p.direction, key=json.dumps(key, sort_keys=True))
            os.replace(tmp, path)
        except OSError:
            pass                 # a read-only cache only costs time
