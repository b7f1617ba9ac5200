#!/usr/bin/env python3
"""Benchmark of the detector's SAWP path against pycwt (issue 3).

Prints, in one run: time per 2 s window (51,200 samples at 25.6 kHz, both bands) for the
project's path (`assess.sawp_curves`, the fast decimated path the detector uses) and for
`pycwt.cwt` on the same scales (plus eq. 5.2), their ratio, the SAWP difference, and the
throughput on a 60 s recording as a multiple of real time. Targets: >= 30x faster than pycwt,
>= 300x real time.

    python src/crossing_detector/benchmarks/bench_sawp.py [--rounds 15]
"""
from __future__ import annotations

import argparse
import os
import statistics
import time

import numpy as np
import pycwt

from crossing_detector import cwt, sawp
from crossing_detector.assess import DetectorConfig, sawp_curves

FS_HZ = 25600.0


def synthetic_recording(seconds: float, seed: int = 0) -> np.ndarray:
    """Noise plus a crossing-like impact (280 Hz + 550 Hz damped bursts) every 0.7 s [m/s^2]."""
    rng = np.random.default_rng(seed)
    n = int(seconds * FS_HZ)
    t = np.arange(n) / FS_HZ
    x = rng.normal(0.0, 1.0, n)
    for t0 in np.arange(0.35, seconds, 0.7):
        on = t >= t0
        dt = t[on] - t0
        env = np.exp(-dt / 0.006)
        x[on] += env * (60 * np.sin(2 * np.pi * 280 * dt) + 30 * np.sin(2 * np.pi * 550 * dt))
    return x.astype(np.float32)


def timed(fn, repeat: int) -> float:
    """Median wall time of fn() [s] after one warm-up call."""
    fn()
    samples = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        samples.append(time.perf_counter() - t0)
    return statistics.median(samples)


def timed_rounds(fns, inner: list[int], rounds: int) -> list[float]:
    """Median wall times [s] of several callables measured in alternating rounds (each runs
    `inner` times in a row per round, as when processing a stream of windows), so that all see
    the same load of the shared machine."""
    for fn in fns:
        fn()
    samples = [[] for _ in fns]
    for _ in range(rounds):
        for fn, k, acc in zip(fns, inner, samples):
            for _ in range(k):
                t0 = time.perf_counter()
                fn()
                acc.append(time.perf_counter() - t0)
    return [statistics.median(a) for a in samples]


def pycwt_sawp(x: np.ndarray, config: DetectorConfig) -> np.ndarray:
    """pycwt.cwt once on the union of both bands' scales, then eq. 5.2 per band."""
    scales = [sawp.band_scales_s(b, config.dj) for b in config.bands_hz]
    w, sj, *_ = pycwt.cwt(x.astype(np.float64), 1 / FS_HZ, freqs=cwt.scale_to_frequency_hz(np.concatenate(scales)))
    power = np.abs(w) ** 2 / sj[:, None] * (config.dj / (FS_HZ * cwt.C_DELTA))
    k = scales[0].size
    return np.stack([power[:k].sum(axis=0), power[k:].sum(axis=0)])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--rounds', type=int, default=15, help='measurement rounds (each: 20 project runs, '
                                                          '1 of each other path)')
    args = ap.parse_args()
    cfg = DetectorConfig()
    print(f'machine: {os.cpu_count()} cores, load average {os.getloadavg()[0]:.2f} (shared with other jobs)')

    window = synthetic_recording(2.0, seed=1)
    assert window.size == 51200
    ours = np.stack(sawp_curves(window, FS_HZ, cfg))
    ref = pycwt_sawp(window, cfg)
    full = sawp.sawp_reference(window, FS_HZ, cfg.bands_hz, cfg.dj)
    all_freqs = cwt.scale_to_frequency_hz(np.concatenate([sawp.band_scales_s(b, cfg.dj) for b in cfg.bands_hz]))
    t_ours, t_full, t_pycwt, t_pycwt_only = timed_rounds([
        lambda: sawp_curves(window, FS_HZ, cfg),
        lambda: sawp.sawp_reference(window, FS_HZ, cfg.bands_hz, cfg.dj),
        lambda: pycwt_sawp(window, cfg),
        lambda: pycwt.cwt(window.astype(np.float64), 1 / FS_HZ, freqs=all_freqs)], [20, 1, 1, 1], args.rounds)
    cold = timed_rounds([lambda: sawp_curves(window, FS_HZ, cfg), lambda: pycwt_sawp(window, cfg)],
                        [1, 1], args.rounds)[0]
    n_scales = sum(sawp.band_scales_s(b, cfg.dj).size for b in cfg.bands_hz)
    print(f'2 s window, 51,200 samples, both bands ({n_scales} scales, dj = 1/{round(1 / cfg.dj)}):')
    print(f'  project fast path (sawp_curves)  {t_ours * 1e3:8.3f} ms   ({cold * 1e3:.3f} ms with caches '
          f'flushed by a pycwt call before every window)')
    print(f'  project full-rate reference      {t_full * 1e3:8.3f} ms')
    print(f'  pycwt.cwt same scales + eq. 5.2  {t_pycwt * 1e3:8.3f} ms')
    print(f'  pycwt.cwt alone (no eq. 5.2)     {t_pycwt_only * 1e3:8.3f} ms')
    print(f'  ratio pycwt / project            {t_pycwt / t_ours:8.1f} x   (target >= 30 x; '
          f'{t_pycwt_only / t_ours:.1f} x against pycwt.cwt alone)')
    for i, band in enumerate(cfg.bands_hz):
        peak = abs(ours[i].max() - ref[i].max()) / ref[i].max()
        worst = np.abs(ours[i] - ref[i]).max() / ref[i].max()
        peak_full = abs(full[i].max() - ref[i].max()) / ref[i].max()
        print(f'  SAWP[{band[0]:g},{band[1]:g}] vs pycwt: peak rel. diff {peak:.2e} (fast), {peak_full:.2e} '
              f'(full rate); max |diff| / peak {worst:.2e} (fast)')

    rec = synthetic_recording(60.0, seed=2)
    t_rec = timed(lambda: sawp_curves(rec, FS_HZ, cfg), 5)
    print(f'60 s recording ({rec.size:,} samples, blocks of {sawp.DEFAULT_BLOCK_SAMPLES:,} with wavelet margins):')
    print(f'  {t_rec:.3f} s -> {60.0 / t_rec:.0f} x real time   (target >= 300 x)')


if __name__ == '__main__':
    main()
