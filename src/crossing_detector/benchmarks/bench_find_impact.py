#!/usr/bin/env python3
"""Cost of `assess.find_impact` (SAWP[band1] crest, then the impact's first major ABA peak, issue
16) against the crest alone (`find_impact` before issue 16), on the windows the localizer cuts:
the settle window (+-50 ms) and a passage window with its search range (3.5 m at 25 m/s); and
the localizer's per-window work (impact and SAWP curves), before and now.

    python benchmarks/bench_find_impact.py [--repeat 200]
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from crossing_detector.assess import find_impact, sawp_curves

FS_HZ = 25600.0


def crest_only(aba: np.ndarray, fs_hz: float, search: tuple[int, int]) -> int:
    """find_impact as it was before issue 16 (the baseline measured): argmax of SAWP[band1] in the
    search range."""
    return search[0] + int(np.argmax(sawp_curves(aba, fs_hz)[0][search[0]:search[1]]))


def localizer_before(aba: np.ndarray, fs_hz: float, search: tuple[int, int]) -> int:
    """What the localizer did per passage window before: find_impact, then the curves again."""
    i = crest_only(aba, fs_hz, search)
    sawp_curves(aba, fs_hz)
    return i


def localizer_now(aba: np.ndarray, fs_hz: float, search: tuple[int, int]) -> int:
    """... and now: the curves once, find_impact on their band 1."""
    return find_impact(aba, fs_hz, search=search, band1=sawp_curves(aba, fs_hz)[0])


def window(n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    t = (np.arange(n) - n // 2) / FS_HZ
    ring = np.where(t >= 0, np.exp(-t / 0.006) * np.sin(2 * np.pi * 290 * t), 0.0)
    return (60 * ring + rng.normal(0, 3, n)).astype(np.float32)


def best_of(fns, x: np.ndarray, search: tuple[int, int], repeat: int, rounds: int = 7) -> list[float]:
    """Least time per call of each function, measured in alternating rounds (a shared machine's
    load then weighs on both alike)."""
    best = [np.inf] * len(fns)
    for _ in range(rounds):
        for k, fn in enumerate(fns):
            fn(x, FS_HZ, search=search)
            t0 = time.perf_counter()
            for _ in range(repeat):
                fn(x, FS_HZ, search=search)
            best[k] = min(best[k], (time.perf_counter() - t0) / repeat)
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--repeat', type=int, default=200)
    args = ap.parse_args()
    print(f"{'window':28s} {'samples':>8s} {'crest only ms':>13s} {'find_impact ms':>14s} {'ratio':>6s}")
    for name, n in (('settle (+-50 ms)', 2560), ('passage, 3.5 m at 25 m/s', 3584)):
        x = window(n, 1)
        search = (n // 4, n - n // 4)
        base, new = best_of([crest_only, find_impact], x, search, args.repeat)
        print(f'{name:28s} {n:8d} {base * 1e3:13.3f} {new * 1e3:14.3f} {new / base:6.2f}')
    x = window(3584, 2)
    base, new = best_of([localizer_before, localizer_now], x, (896, 2688), args.repeat)
    print(f"{'localizer window (+curves)':28s} {3584:8d} {base * 1e3:13.3f} {new * 1e3:14.3f} {new / base:6.2f}")


if __name__ == '__main__':
    main()
