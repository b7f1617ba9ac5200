"""Synthetic passage windows for the detector tests (no test functions here).

A wheel-crossing impact excites the two characteristic bands of thesis 5.3.2 (~280 Hz and
~550 Hz); a local irregularity of the nose adds a later ~550 Hz burst (arrow B of Fig. 5.10).
"""
import numpy as np

FS_HZ = 25600.0


def burst(n: int, fs_hz: float, t0_s: float, freq_hz: float, amplitude: float, decay_s: float = 0.006):
    """Damped sinusoid starting at t0 [m/s^2]."""
    t = np.arange(n) / fs_hz - t0_s
    on = t >= 0
    out = np.zeros(n)
    out[on] = amplitude * np.exp(-t[on] / decay_s) * np.sin(2 * np.pi * freq_hz * t[on])
    return out


def window(n: int = 25600, fs_hz: float = FS_HZ, impact_s: float | None = None, a1: float = 50.0,
           a2: float = 20.0, extra_delay_s: float | None = None, extra_amplitude: float = 0.0,
           noise: float = 0.5, seed: int = 0, f1_hz: float = 280.0, f2_hz: float = 550.0) -> np.ndarray:
    """Window with an impact (band-1 amplitude a1, band-2 amplitude a2) and optionally a second
    band-2 burst `extra_delay_s` after it; white noise of std `noise`."""
    rng = np.random.default_rng(seed)
    impact_s = n / fs_hz / 2 if impact_s is None else impact_s
    x = rng.normal(0.0, noise, n)
    x += burst(n, fs_hz, impact_s, f1_hz, a1)
    x += burst(n, fs_hz, impact_s, f2_hz, a2)
    if extra_delay_s is not None:
        x += burst(n, fs_hz, impact_s + extra_delay_s, f2_hz, extra_amplitude)
    return x.astype(np.float32)
