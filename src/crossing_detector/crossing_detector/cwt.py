"""Morlet continuous wavelet transform with Torrence and Compo (1998) conventions (thesis 4.2.1
eq. 4.1-4.2, 5.2.1 eq. 5.1), computed in the frequency domain.

Conventions (Torrence and Compo 1998, the thesis' reference [34]/[36]):
  psi_hat(s w) = pi^-1/4 H(w) exp(-(s w - omega0)^2 / 2),  omega0 = 6
  W_n(s)       = IFFT[ X_k sqrt(2 pi s / dt) conj(psi_hat(s w_k)) ]_n          (T&C eq. 4, 6)
  f(s)         = 1 / (FOURIER_FACTOR s),  FOURIER_FACTOR = 4 pi / (omega0 + sqrt(2 + omega0^2)) ~ 1.033
  COI e-folding time sqrt(2) s.

Scales lie on one grid for every use (pictures and both detection bands):
  f_k = REFERENCE_FREQUENCY_HZ * 2^(k dj),  s_k = 1 / (FOURIER_FACTOR f_k),  k integer,
so s_j = s0 2^(j dj) inside any band and the band scales of the detector are exactly the scales
of the 150-1500 Hz picture (thesis 5.3.2).

Speed: the Morlet spectrum is Gaussian, so every scale's transform is band-limited. `cwt_decimated`
evaluates W at a coarse, evenly spaced set of instants with a short inverse FFT over the bins the
wavelet actually covers (shifted to base band; |W| does not depend on the shift). No anti-alias
filter is involved: the only approximation is dropping spectral bins where the wavelet is below
SPECTRAL_EPS of its peak.
"""
from __future__ import annotations

import functools
import math

import numpy as np
import scipy.fft as sfft

OMEGA0 = 6.0
C_DELTA = 0.776                       # reconstruction factor for omega0 = 6 (T&C Table 2)
FOURIER_FACTOR = 4.0 * math.pi / (OMEGA0 + math.sqrt(2.0 + OMEGA0 ** 2))   # ~1.033
COI_EFOLD = math.sqrt(2.0)            # e-folding time of the Morlet, in scales
REFERENCE_FREQUENCY_HZ = 1000.0       # anchor of the scale grid
SPECTRAL_EPS = 1e-9                   # relative wavelet amplitude below which spectral bins are dropped
# |s w - omega0| beyond which psi_hat < SPECTRAL_EPS of its peak; also the time half-support (in
# scales) beyond which the Gaussian envelope is below SPECTRAL_EPS.
SUPPORT_SIGMAS = math.sqrt(-2.0 * math.log(SPECTRAL_EPS))
_NORM = math.pi ** -0.25


def scale_to_frequency_hz(scale_s):
    """Fourier frequency of a Morlet scale (T&C section 3h)."""
    return 1.0 / (FOURIER_FACTOR * np.asarray(scale_s, dtype=float))


def frequency_to_scale_s(freq_hz):
    return 1.0 / (FOURIER_FACTOR * np.asarray(freq_hz, dtype=float))


def band_frequencies_hz(f_lo_hz: float, f_hi_hz: float, dj: float) -> np.ndarray:
    """Grid frequencies f_k = 1000 Hz 2^(k dj) with f_lo <= f_k <= f_hi, descending (ascending scale)."""
    if not 0.0 < f_lo_hz < f_hi_hz:
        raise ValueError(f'band must satisfy 0 < f_lo < f_hi, got [{f_lo_hz}, {f_hi_hz}] Hz')
    k_lo = math.ceil(math.log2(f_lo_hz / REFERENCE_FREQUENCY_HZ) / dj - 1e-9)
    k_hi = math.floor(math.log2(f_hi_hz / REFERENCE_FREQUENCY_HZ) / dj + 1e-9)
    if k_hi < k_lo:
        raise ValueError(f'no scale of the grid (dj={dj}) lies in [{f_lo_hz}, {f_hi_hz}] Hz; use a smaller dj')
    k = np.arange(k_hi, k_lo - 1, -1)
    return REFERENCE_FREQUENCY_HZ * 2.0 ** (k * dj)


def wavelet_half_support_samples(scale_s: float, fs_hz: float) -> int:
    """Samples either side of a wavelet centre beyond which its envelope is < SPECTRAL_EPS."""
    return int(math.ceil(SUPPORT_SIGMAS * scale_s * fs_hz))


def wavelet_efold_length_samples(scale_s: float, fs_hz: float) -> int:
    """Length of the wavelet between its e-folding points (2 sqrt(2) s, the COI width, T&C 3g)."""
    return int(math.ceil(2.0 * COI_EFOLD * scale_s * fs_hz))


def cone_of_influence_s(n: int, fs_hz: float) -> np.ndarray:
    """Cone of influence as a Fourier period [s] per sample (T&C 3g): periods above it feel the edges."""
    dt = 1.0 / fs_hz
    edge = np.minimum(np.arange(n), np.arange(n)[::-1]) + 1.0
    return FOURIER_FACTOR / COI_EFOLD * dt * edge


def fft_length(n: int, fs_hz: float, max_scale_s: float) -> int:
    """Zero-padded FFT length that keeps the circular convolution free of wrap-around."""
    return sfft.next_fast_len(n + wavelet_half_support_samples(max_scale_s, fs_hz) + 1, real=True)


@functools.lru_cache(maxsize=16)
def _plan(nfft: int, fs_hz: float, scales: tuple[float, ...], dtype_name: str):
    """Spectral slice [k0, k1), inverse-FFT length m and conjugate wavelet spectra for a set of scales."""
    s = np.asarray(scales)
    df = fs_hz / nfft
    w_lo = np.maximum(OMEGA0 - SUPPORT_SIGMAS, 0.0) / s.max()
    w_hi = (OMEGA0 + SUPPORT_SIGMAS) / s.min()
    k0 = max(int(math.floor(w_lo / (2 * math.pi * df))), 0)
    k1 = min(int(math.ceil(w_hi / (2 * math.pi * df))) + 1, nfft // 2 + 1)
    bins = k1 - k0
    # |W|^2 spans +-bins; sample it at >= 2*bins points so its Fourier series is exact
    m = min(sfft.next_fast_len(2 * bins + 1), nfft)
    omega = 2 * math.pi * df * np.arange(k0, k1)
    so = s[:, None] * omega[None, :]
    psi = (np.sqrt(2 * math.pi * s * fs_hz)[:, None] * _NORM) * np.exp(-0.5 * (so - OMEGA0) ** 2)
    cdtype = np.complex64 if dtype_name == 'float32' else np.complex128
    psi = psi.astype(cdtype)
    psi.setflags(write=False)
    return k0, k1, m, psi


def spectrum(x: np.ndarray, nfft: int) -> np.ndarray:
    """One-sided spectrum of the zero-padded signal."""
    return sfft.rfft(x, n=nfft)


def cwt_decimated(x_spec: np.ndarray, nfft: int, fs_hz: float, scales_s: np.ndarray,
                  dtype: str = 'float64') -> tuple[np.ndarray, int]:
    """W_n(s_j) sampled at m evenly spaced instants t_i = i nfft / (m fs) of the padded period.

    Only |W| is meaningful (the base-band shift multiplies W by a unit phasor). Returns (W, m) with
    W of shape (len(scales_s), m).
    """
    k0, k1, m, psi = _plan(nfft, float(fs_hz), tuple(float(v) for v in scales_s), dtype)
    y = x_spec[k0:k1] * psi
    w = sfft.ifft(y, n=m, axis=-1, overwrite_x=True)
    w *= m / nfft
    return w, m


def cwt(x: np.ndarray, fs_hz: float, scales_s: np.ndarray) -> np.ndarray:
    """Full-rate Morlet CWT W_n(s_j), shape (len(scales_s), len(x)) (thesis eq. 4.1 / 5.1)."""
    x = np.asarray(x, dtype=float)
    scales_s = np.asarray(scales_s, dtype=float)
    nfft = fft_length(x.size, fs_hz, scales_s.max())
    spec = spectrum(x, nfft)
    omega = 2 * math.pi * sfft.rfftfreq(nfft, 1.0 / fs_hz)
    psi = (np.sqrt(2 * math.pi * scales_s * fs_hz)[:, None] * _NORM) * np.exp(
        -0.5 * (scales_s[:, None] * omega[None, :] - OMEGA0) ** 2)
    full = np.zeros((scales_s.size, nfft), dtype=complex)
    full[:, :spec.size] = spec * psi        # analytic: negative frequencies are zero (H(w))
    return sfft.ifft(full, axis=-1)[:, :x.size]


def wavelet_power(w: np.ndarray) -> np.ndarray:
    """Wavelet power spectrum |W_n(s)|^2 (thesis 5.2.1, Fig. 5.5(b))."""
    return np.abs(w) ** 2


def global_wavelet_power(w: np.ndarray) -> np.ndarray:
    """Global wavelet power spectrum, the WPS averaged over time at each scale (thesis eq. 4.2)."""
    return wavelet_power(w).mean(axis=-1)
