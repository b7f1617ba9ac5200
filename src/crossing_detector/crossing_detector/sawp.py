"""Scale-averaged wavelet power (thesis 5.2.1 eq. 5.2):

    SAWP_n[f1, f2] = dj dt / C_delta * sum_j |W_n(s_j)|^2 / s_j   over the grid scales with f(s_j) in [f1, f2]

in (m/s^2)^2 for ABA in m/s^2. Two paths with one definition:
  * `sawp_reference`: the full-rate CWT (`cwt.cwt`), the accuracy reference;
  * `sawp_fast`: each band's CWT evaluated at a decimated rate with short inverse FFTs
    (`cwt.cwt_decimated`), the band-limited SAWP brought back to every sample by windowed-sinc
    interpolation. Within 1e-4 of the reference (tests), a small fraction of the cost.
Long recordings go through `sawp_blocked`: blocks with margins of the longest wavelet support, so
the result does not depend on where the recording is cut, and memory stays bounded.
"""
from __future__ import annotations

import functools
import math
import numbers
from typing import Sequence

import numpy as np

from . import cwt as _cwt

Band = tuple[float, float]
DEFAULT_BLOCK_SAMPLES = 1 << 16


def is_finite_number(v) -> bool:
    """A real, finite number (bools excluded)."""
    return isinstance(v, numbers.Real) and not isinstance(v, bool) and math.isfinite(v)


#: largest plausible |ABA| sample: 100,000 g is beyond any axle-box accelerometer's range (thesis
#: 4.2.1); larger values are corrupt data (and would overflow the float32 SAWP).
MAX_ABA_MPS2 = 1e6
#: plausible gamma (raw nominal SAWP[band1] at the impact, eq. 5.3): below 1e-9 (m/s^2)^2 is under
#: any accelerometer's noise floor, above 1e15 needs samples beyond MAX_ABA_MPS2.
GAMMA_RANGE_MPS4 = (1e-9, 1e15)


def require_gamma(name: str, v) -> float:
    """gamma as float, or ValueError: positive, finite and within GAMMA_RANGE_MPS4."""
    g = require_positive(name, v)
    lo, hi = GAMMA_RANGE_MPS4
    if not lo <= g <= hi:
        raise ValueError(f'{name} {g:g} (m/s^2)^2 is outside the plausible range [{lo:g}, {hi:g}]')
    return g


def require_positive(name: str, v) -> float:
    """v as float, or ValueError naming the quantity."""
    if not is_finite_number(v) or v <= 0:
        raise ValueError(f'{name} must be a positive finite number, got {v!r}')
    return float(v)


def band_scales_s(band_hz: Band, dj: float) -> np.ndarray:
    """Grid scales whose Fourier frequency lies in the band (ascending scale)."""
    return _cwt.frequency_to_scale_s(_cwt.band_frequencies_hz(band_hz[0], band_hz[1], dj))


def sawp_weights(scales_s: np.ndarray, dj: float, fs_hz: float) -> np.ndarray:
    """dj dt / (C_delta s_j) of eq. 5.2."""
    return dj / (fs_hz * _cwt.C_DELTA * np.asarray(scales_s))


@functools.lru_cache(maxsize=8)
def min_window_samples(bands_hz: tuple[Band, ...], dj: float, fs_hz: float) -> int:
    """Length of the longest wavelet used (between its e-folding points, the COI width)."""
    s_max = max(band_scales_s(b, dj).max() for b in bands_hz)
    return _cwt.wavelet_efold_length_samples(s_max, fs_hz)


def validate_signal(x, fs_hz: float, bands_hz: Sequence[Band], dj: float) -> np.ndarray:
    """The window as a 1-D float array, or ValueError with a one-line reason."""
    require_positive('sample rate', fs_hz)
    top = max(b[1] for b in bands_hz)
    if fs_hz < 2.0 * top:
        raise ValueError(f'sample rate {fs_hz:g} Hz is below twice the top band frequency {top:g} Hz')
    arr = np.asarray(x)
    if arr.ndim != 1:
        raise ValueError(f'ABA window must be 1-D, got shape {arr.shape}')
    if arr.size == 0:
        raise ValueError('ABA window is empty')
    if not np.issubdtype(arr.dtype, np.number) or np.iscomplexobj(arr):
        raise ValueError(f'ABA window must be real numbers, got dtype {arr.dtype}')
    if not math.isfinite(arr.sum()):                   # cheap; exact count only when it fails
        bad = int(np.count_nonzero(~np.isfinite(arr)))
        raise ValueError(f'ABA window contains {bad} NaN/inf samples' if bad else
                         'ABA window values are too large to sum (overflow)')
    peak = max(float(arr.max()), -float(arr.min()))     # max |x| without its temporary
    if peak > MAX_ABA_MPS2:
        raise ValueError(f'ABA window has samples up to {peak:.3g} m/s^2, beyond any accelerometer '
                         f'(limit {MAX_ABA_MPS2:g} m/s^2): corrupt data or wrong unit')
    need = min_window_samples(tuple(tuple(b) for b in bands_hz), float(dj), float(fs_hz))
    if arr.size < need:
        raise ValueError(f'ABA window of {arr.size} samples is shorter than the longest wavelet '
                         f'({need} samples at {fs_hz:g} Hz)')
    return arr


def sawp_reference(x: np.ndarray, fs_hz: float, bands_hz: Sequence[Band], dj: float) -> np.ndarray:
    """SAWP per band from the full-rate CWT, shape (len(bands), len(x)), float64."""
    x = np.asarray(x, dtype=float)
    out = np.empty((len(bands_hz), x.size))
    for i, band in enumerate(bands_hz):
        s = band_scales_s(band, dj)
        out[i] = sawp_weights(s, dj, fs_hz) @ _cwt.wavelet_power(_cwt.cwt(x, fs_hz, s))
    return out


# Fast path (issue 3 "decimation"): |W|^2 of a band is band-limited to the spectral support of its
# wavelets (cut where they fall below FAST_EPS of their peak). It is evaluated on a grid decimated
# by D (a power of two, so FFT lengths stay fast) with R = fs / D >= FAST_OVERSAMPLING x that
# support, and brought back to every sample by a Kaiser-windowed sinc interpolator of INTERP_TAPS
# taps (small matrix products). Tests hold it within 1e-3 of pycwt (measured ~1e-4); the issue
# allows 0.5 %.
FAST_EPS = 1e-3
FAST_OVERSAMPLING = 1.6
INTERP_TAPS = 16
INTERP_KAISER_BETA = 8.0
# OpenBLAS multi-threads a GEMM above m*n*k = 262144; on a shared 2-core machine its threads cost
# more than they give, so the interpolation products are kept below that size.
BLAS_SINGLE_THREAD_MNK = 262144


@functools.lru_cache(maxsize=8)
def _interp_kernel(decimation: int, dtype_name: str) -> np.ndarray:
    """(INTERP_TAPS, D) polyphase weights: column p interpolates at p/D between grid points."""
    half = INTERP_TAPS // 2
    d = np.arange(decimation)[None, :] / decimation + (half - 1) - np.arange(INTERP_TAPS)[:, None]
    window = np.i0(INTERP_KAISER_BETA * np.sqrt(np.clip(1.0 - (d / half) ** 2, 0.0, None)))
    h = np.sinc(d) * window
    h /= h.sum(axis=0, keepdims=True)
    h = h.astype(dtype_name)
    h.setflags(write=False)
    return h


@functools.lru_cache(maxsize=16)
def _band_plan(band_hz: Band, dj: float, fs_hz: float) -> tuple[np.ndarray, np.ndarray, int]:
    """(scales, weights, decimation) of a band: the same for every window length (`fast_plan`
    misses on each new length)."""
    s = band_scales_s(band_hz, dj)
    f_lo, f_hi = _cwt.spectral_support_hz(s, FAST_EPS)
    w = sawp_weights(s, dj, fs_hz)
    s.flags.writeable = w.flags.writeable = False
    return s, w, _cwt.decimation_for(fs_hz, f_hi - f_lo, FAST_OVERSAMPLING)


@functools.lru_cache(maxsize=8)
def fast_plan(n: int, fs_hz: float, bands_hz: tuple[Band, ...], dj: float,
              plan_bands_hz: tuple[Band, ...] | None = None):
    """(nfft, [(scales, weights, decimation), ...] of `bands_hz`) for windows of n samples. The FFT
    length is set by `plan_bands_hz` (default `bands_hz`): a subset of the bands planned with all
    of them gives the same values as all of them."""
    bands = [_band_plan(b, dj, fs_hz) for b in bands_hz]
    planned = bands if plan_bands_hz is None else [_band_plan(b, dj, fs_hz) for b in plan_bands_hz]
    nfft = _cwt.fft_length(n, fs_hz, max(b[0].max() for b in planned), multiple_of=max(b[2] for b in planned))
    return nfft, bands


def _bands_key(bands_hz: Sequence[Band] | None) -> tuple[Band, ...] | None:
    return None if bands_hz is None else tuple((float(b[0]), float(b[1])) for b in bands_hz)


def sawp_fast(x: np.ndarray, fs_hz: float, bands_hz: Sequence[Band], dj: float,
              dtype: str = 'float64', plan_bands_hz: Sequence[Band] | None = None) -> np.ndarray:
    """SAWP per band from the decimated CWT, interpolated to every sample, shape (len(bands), len(x));
    `plan_bands_hz`: the bands that set the FFT length (see `fast_plan`)."""
    x = np.asarray(x, dtype=dtype)
    n = x.size
    nfft, bands = fast_plan(n, float(fs_hz), _bands_key(bands_hz), float(dj), _bands_key(plan_bands_hz))
    spec = _cwt.spectrum(x, nfft)
    out = np.empty((len(bands), n), dtype=dtype)
    half = INTERP_TAPS // 2
    for i, (s, weights, dec) in enumerate(bands):
        w = _cwt.cwt_decimated(spec, nfft, fs_hz, s, dec, FAST_EPS, dtype)
        power = np.einsum('j,jm->m', weights.astype(dtype), w.real ** 2 + w.imag ** 2)   # eq. 5.2, coarse grid
        rows = -(-n // dec)
        ext = power.take(np.arange(1 - half, rows + half), mode='wrap')    # the padded period is periodic
        # its INTERP_TAPS-long windows, one per row (sliding_window_view's view, without its checks)
        taps = np.ndarray((rows, INTERP_TAPS), ext.dtype, ext, strides=(ext.strides[0],) * 2)
        fine = np.empty((rows, dec), dtype=dtype)
        kernel = _interp_kernel(dec, dtype)
        chunk = max(BLAS_SINGLE_THREAD_MNK // (INTERP_TAPS * dec), 1)
        for r in range(0, rows, chunk):
            np.matmul(taps[r:r + chunk], kernel, out=fine[r:r + chunk])
        out[i] = fine.ravel()[:n]
    return out


def sawp_blocked(x: np.ndarray, fs_hz: float, bands_hz: Sequence[Band], dj: float,
                 block_samples: int = DEFAULT_BLOCK_SAMPLES, dtype: str = 'float64',
                 plan_bands_hz: Sequence[Band] | None = None) -> np.ndarray:
    """`sawp_fast` over blocks of `block_samples` with margins of the longest wavelet support (of
    `plan_bands_hz`, default `bands_hz`, as `sawp_fast`'s FFT length).

    Each block is transformed together with `margin` samples of its neighbours and only its own
    samples are kept, so the result equals the one-shot transform of the whole recording (to the
    SPECTRAL_EPS truncation of the wavelet) whatever the block length.
    """
    if block_samples <= 0:
        raise ValueError(f'block_samples must be positive, got {block_samples}')
    n = len(x)
    if n <= block_samples:
        return sawp_fast(x, fs_hz, bands_hz, dj, dtype, plan_bands_hz)
    s_max = max(band_scales_s(b, dj).max() for b in (bands_hz if plan_bands_hz is None else plan_bands_hz))
    margin = _cwt.wavelet_half_support_samples(s_max, fs_hz)
    out = np.empty((len(bands_hz), n), dtype=np.float32 if dtype == 'float32' else np.float64)
    for a in range(0, n, block_samples):
        b = min(a + block_samples, n)
        lo, hi = max(a - margin, 0), min(b + margin, n)
        out[:, a:b] = sawp_fast(x[lo:hi], fs_hz, bands_hz, dj, dtype, plan_bands_hz)[:, a - lo:b - lo]
    return out
