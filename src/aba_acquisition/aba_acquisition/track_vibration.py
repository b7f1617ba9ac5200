"""Plain-track axle-box vibration, ROS-free: the `simulated` accelerometer source and the
background the simulation bridge adds its welds and crossings to.

Model (per channel, in m/s^2):

    a(t) = g(V) * [ n(t) + s(t) ] + e(t)

* n(t): broadband rail/wheel roughness response, white Gaussian noise shaped by resonances
  of the wheel-track system: the P2 mode (~70 Hz), the rail-on-railpad mode (~300 Hz; thesis
  4.3.1 cites 300 Hz as a plain-track ABA major frequency at squats), the pinned-pinned
  mode (~1 kHz) and a broad floor low-passed at 3 kHz (thesis 4.2.1: ABA of interest up to
  3 kHz). Scaled so that its RMS is `rms_at_ref_mps2` at `ref_speed_mps`.
* s(t): the sleeper-passing excitation, a periodic signal at f = V / sleeper_spacing_m and its
  harmonics (thesis 2.3: the 35 Hz component of the measured ABA at 21 m/s; the thesis'
  model track has 30 spans in 17.8 m, i.e. ~0.6 m per span, 2.2.1). Its share of the RMS is
  `sleeper_fraction`.
* g(V) = (V / ref_speed_mps) ** speed_exponent: energy rises with speed (thesis 4.3.1: the
  amplitude grew 30-77 % from 28 to 36 km/h, i.e. an exponent of about 1 to 2; default 1.2).
* e(t): the sensor/DAQ noise floor, present at stand-still too (`noise_floor_mps2` RMS).

The generator is stateful: filter states, the sleeper phase and one random stream per channel
carry over between calls, so for a constant speed the samples do not depend on how the stream is
cut into blocks. Within a block the speed is ramped linearly from the previous call's speed.
Deterministic for a given seed.
"""
from __future__ import annotations

from typing import Sequence

import numpy as np
from scipy import signal

#: (centre frequency [Hz], quality factor, relative amplitude) of the shaped roughness response
RESONANCES = ((70.0, 2.0, 0.6), (300.0, 3.0, 1.0), (1000.0, 5.0, 0.5))
#: cut-off of the broadband floor [Hz] (thesis 4.2.1: ABA up to 3 kHz)
FLOOR_CUTOFF_HZ = 3000.0
FLOOR_AMPLITUDE = 0.35
#: relative amplitudes of the sleeper-passing harmonics 1, 2, 3, ...
SLEEPER_HARMONICS = (1.0, 0.5, 0.3, 0.15)


class TrackVibration:
    """Stateful multi-channel plain-track ABA generator (see module docstring)."""

    def __init__(self, n_channels: int, fs_hz: float, seed: int, *,
                 rms_at_ref_mps2: float = 15.0, ref_speed_mps: float = 21.0,
                 speed_exponent: float = 1.2, sleeper_spacing_m: float = 0.6,
                 sleeper_fraction: float = 0.3, noise_floor_mps2: float = 0.05,
                 channel_gains: Sequence[float] | None = None) -> None:
        if n_channels < 1:
            raise ValueError(f'n_channels must be >= 1, got {n_channels}')
        if not fs_hz > 2 * FLOOR_CUTOFF_HZ:
            raise ValueError(f'fs_hz must exceed {2 * FLOOR_CUTOFF_HZ} Hz, got {fs_hz}')
        for name, v in (('rms_at_ref_mps2', rms_at_ref_mps2), ('ref_speed_mps', ref_speed_mps),
                        ('sleeper_spacing_m', sleeper_spacing_m)):
            if not v > 0:
                raise ValueError(f'{name} must be > 0, got {v}')
        if not 0.0 <= sleeper_fraction < 1.0:
            raise ValueError(f'sleeper_fraction must be in [0, 1), got {sleeper_fraction}')
        gains = np.ones(n_channels) if channel_gains is None else np.asarray(channel_gains, float)
        if gains.shape != (n_channels,):
            raise ValueError(f'channel_gains needs {n_channels} entries, got {gains.shape}')
        self.n_channels = n_channels
        self.fs_hz = float(fs_hz)
        self.ref_speed_mps = float(ref_speed_mps)
        self.speed_exponent = float(speed_exponent)
        self.sleeper_spacing_m = float(sleeper_spacing_m)
        self.noise_floor_mps2 = float(noise_floor_mps2)
        self._gains = gains[:, None]

        self._sos = self._shaping_filter(self.fs_hz)
        unit_rms = self._white_noise_rms_gain(self._sos)
        self._noise_scale = rms_at_ref_mps2 * np.sqrt(1.0 - sleeper_fraction) / unit_rms
        harm = np.asarray(SLEEPER_HARMONICS)
        self._harmonics = harm * (rms_at_ref_mps2 * np.sqrt(sleeper_fraction)
                                  / np.sqrt(np.sum(harm ** 2) / 2.0))
        self._orders = np.arange(1, len(harm) + 1)[:, None]

        seeds = np.random.SeedSequence(seed).spawn(2 * n_channels + 1)
        self._rngs = [np.random.default_rng(s) for s in seeds[:n_channels]]
        self._floor_rngs = [np.random.default_rng(s) for s in seeds[n_channels:2 * n_channels]]
        self._phase_offsets = np.random.default_rng(seeds[-1]).uniform(0, 2 * np.pi, (n_channels, 1))
        self._zi = np.zeros((self._sos.shape[0], n_channels, 2))
        self._phase_rad = 0.0            # sleeper-passing phase of the fundamental
        self._speed_mps: float | None = None

    @staticmethod
    def _shaping_filter(fs_hz: float) -> np.ndarray:
        """Second-order sections [b0 b1 b2 a0 a1 a2] applied in PARALLEL (outputs summed)."""
        sections = []
        for f0, q, amp in RESONANCES:
            b, a = signal.iirpeak(f0, q, fs=fs_hz)
            sections.append(np.hstack([amp * b, a]))
        b, a = signal.butter(2, FLOOR_CUTOFF_HZ, fs=fs_hz)
        sections.append(np.hstack([FLOOR_AMPLITUDE * b, a]))
        return np.asarray(sections)

    @staticmethod
    def _white_noise_rms_gain(sos: np.ndarray) -> float:
        """RMS of the summed parallel sections' output for unit-variance white noise."""
        h_total = 0.0
        for sec in sos:
            _, h = signal.freqz(sec[:3], sec[3:], worN=1 << 15)
            h_total = h_total + h
        return float(np.sqrt(np.mean(np.abs(h_total) ** 2)))

    def gain(self, speed_mps: float | np.ndarray) -> np.ndarray:
        """Speed-dependent amplitude factor g(V) (thesis 4.3.1), 0 at stand-still."""
        v = np.abs(np.asarray(speed_mps, dtype=float))
        return (v / self.ref_speed_mps) ** self.speed_exponent

    def _filter(self, white: np.ndarray) -> np.ndarray:
        out = np.zeros_like(white)
        for k, sec in enumerate(self._sos):
            y, self._zi[k] = signal.lfilter(sec[:3], sec[3:], white, axis=1, zi=self._zi[k])
            out += y
        return out

    def next_block(self, n_samples: int, speed_mps: float) -> np.ndarray:
        """The next `n_samples` of every channel, (n_channels, n_samples) float32 [m/s^2];
        the speed ramps linearly from the previous call's speed to `speed_mps`."""
        if n_samples < 0:
            raise ValueError(f'n_samples must be >= 0, got {n_samples}')
        if not np.isfinite(speed_mps):
            raise ValueError(f'speed_mps must be finite, got {speed_mps}')
        start = speed_mps if self._speed_mps is None else self._speed_mps
        self._speed_mps = float(speed_mps)
        if n_samples == 0:
            return np.zeros((self.n_channels, 0), dtype=np.float32)
        ramp = np.arange(1, n_samples + 1) / n_samples
        speed = start + (speed_mps - start) * ramp                      # (n,)
        white = np.stack([rng.standard_normal(n_samples) for rng in self._rngs])
        rough = self._filter(white) * self._noise_scale
        # sleeper passing: instantaneous frequency V / spacing, integrated phase
        dphi = 2 * np.pi * np.abs(speed) / self.sleeper_spacing_m / self.fs_hz
        phase = self._phase_rad + np.cumsum(dphi)
        self._phase_rad = float(phase[-1] % (2 * np.pi))
        sleeper = np.zeros((self.n_channels, n_samples))
        for order, amp in zip(self._orders[:, 0], self._harmonics):
            sleeper += amp * np.sin(order * (phase[None, :] + self._phase_offsets))
        floor = np.stack([rng.standard_normal(n_samples) for rng in self._floor_rngs]) * self.noise_floor_mps2
        out = self._gains * (self.gain(speed)[None, :] * (rough + sleeper)) + floor
        return out.astype(np.float32)

    @property
    def sleeper_frequency_hz(self) -> float:
        """Sleeper-passing frequency at the latest speed (thesis 2.3: 35 Hz at 21 m/s)."""
        return abs(self._speed_mps or 0.0) / self.sleeper_spacing_m
