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
evaluates W at every D-th sample with a short inverse FFT over the bins the wavelets actually
cover (shifted to base band; |W| does not depend on the shift). No anti-alias filter is involved:
the only approximation is dropping spectral bins where the wavelets are below `eps` of their peak.
Windows are zero-padded by the time half-support where the envelope falls below SPECTRAL_EPS, so
the circular FFT convolution equals the linear one (block independence, see sawp.sawp_blocked).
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
SPECTRAL_EPS = 1e-9                   # relative envelope amplitude that bounds the wavelet's time support
# time half-support (in scales) beyond which the Gaussian envelope is below SPECTRAL_EPS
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
    edge = n / 2.0 - np.abs(np.arange(n) - (n - 1) / 2.0)   # distance to the nearer edge [samples]
    return FOURIER_FACTOR / COI_EFOLD / fs_hz * edge


def fft_length(n: int, fs_hz: float, max_scale_s: float, multiple_of: int = 1) -> int:
    """Zero-padded FFT length (5-smooth, a multiple of `multiple_of`) that keeps the circular
    convolution free of wrap-around over the window."""
    need = n + wavelet_half_support_samples(max_scale_s, fs_hz) + 1
    return multiple_of * sfft.next_fast_len(-(-need // multiple_of), real=True)


def spectral_support_hz(scales_s: np.ndarray, eps: float) -> tuple[float, float]:
    """Frequencies outside which every wavelet of `scales_s` is below `eps` of its spectral peak."""
    c = math.sqrt(-2.0 * math.log(eps))
    s = np.asarray(scales_s)
    return max(OMEGA0 - c, 0.0) / (2 * math.pi * s.max()), (OMEGA0 + c) / (2 * math.pi * s.min())


@functools.lru_cache(maxsize=16)
def _decimated_plan(nfft: int, fs_hz: float, scales: tuple[float, ...], decimation: int, eps: float,
                    dtype_name: str):
    """Spectral slice [k0, k1) and conjugate wavelet spectra (T&C eq. 6 normalization) on it."""
    s = np.asarray(scales)
    df = fs_hz / nfft
    f_lo, f_hi = spectral_support_hz(s, eps)
    k0 = int(math.floor(f_lo / df))
    k1 = min(int(math.ceil(f_hi / df)) + 1, nfft // 2 + 1)
    if k1 - k0 > nfft // decimation:
        raise ValueError(f'decimation {decimation} too large for scales down to {s.min():g} s')
    omega = 2 * math.pi * df * np.arange(k0, k1)
    # 1/decimation: the inverse FFT of length nfft/decimation is normalized by that length
    psi = (np.sqrt(2 * math.pi * s * fs_hz)[:, None] * (_NORM / decimation)) * np.exp(
        -0.5 * (s[:, None] * omega[None, :] - OMEGA0) ** 2)
    psi = psi.astype(np.complex64 if dtype_name == 'float32' else np.complex128)
    psi.setflags(write=False)
    return k0, k1, psi


def decimation_for(fs_hz: float, support_hz: float, oversampling: float) -> int:
    """Largest power-of-two decimation whose rate stays >= oversampling x support_hz (>= 1)."""
    return 1 << max(int(math.floor(math.log2(max(fs_hz / (oversampling * support_hz), 1.0)))), 0)


def spectrum(x: np.ndarray, nfft: int) -> np.ndarray:
    """One-sided spectrum of the zero-padded signal."""
    return sfft.rfft(x, n=nfft)


def cwt_decimated(x_spec: np.ndarray, nfft: int, fs_hz: float, scales_s: np.ndarray, decimation: int,
                  eps: float, dtype: str = 'float64') -> np.ndarray:
    """|W|-exact Morlet CWT at every `decimation`-th sample of the padded period.

    Uses only the spectral bins where the wavelets exceed `eps` of their peak, shifted to base
    band: W is multiplied by a unit phasor, |W| and |W|^2 are unaffected. Returns an array of shape
    (len(scales_s), nfft // decimation); `nfft` must be a multiple of `decimation`.
    """
    if nfft % decimation:
        raise ValueError(f'FFT length {nfft} is not a multiple of the decimation {decimation}')
    m = nfft // decimation
    k0, k1, psi = _decimated_plan(nfft, float(fs_hz), tuple(float(v) for v in scales_s), int(decimation),
                                  float(eps), dtype)
    return sfft.ifft(x_spec[k0:k1] * psi, n=m, axis=-1, overwrite_x=True)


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


def wavelet_power_spectrum(x: np.ndarray, fs_hz: float, f_lo_hz: float, f_hi_hz: float, dj: float,
                           eps: float = 1e-4) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """WPS |W_n(s)|^2 for pictures (thesis 5.3.2: 150-1500 Hz), on a decimated time grid.

    Returns (freqs_hz descending, sample indices of the columns, power of shape (freqs, columns)).
    """
    x = np.asarray(x, dtype=np.float32)
    freqs = band_frequencies_hz(f_lo_hz, f_hi_hz, dj)
    scales = frequency_to_scale_s(freqs)
    f_lo, f_hi = spectral_support_hz(scales, eps)
    dec = decimation_for(fs_hz, f_hi - f_lo + 2 * fs_hz / x.size, 1.0)
    nfft = fft_length(x.size, fs_hz, scales.max(), multiple_of=dec)
    w = cwt_decimated(spectrum(x, nfft), nfft, fs_hz, scales, dec, eps, 'float32')
    cols = -(-x.size // dec)
    return freqs, np.arange(cols) * dec, wavelet_power(w[:, :cols])

