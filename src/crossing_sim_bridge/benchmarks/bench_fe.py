"""Benchmark the reduced FE model: wall time of one 2 s passage and its ratio to real time.

    python benchmarks/bench_fe.py [--seconds 2.0] [--repeat 2]

The track modes are computed once per parameter set (first call) and cached in the process; the
bridge synthesizes many passages in one process, so both figures are printed. Wall time depends
on what else runs on the machine; the process CPU time beside it does much less.
"""
from __future__ import annotations

import argparse
import os
import sys
import time

from crossing_sim_bridge.synthesis import merge_params, synthesize_passage
from crossing_sim_bridge.track import TrackParams, track_modes


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument('--seconds', type=float, default=2.0, help='passage duration to synthesize')
    ap.add_argument('--repeat', type=int, default=2)
    args = ap.parse_args(argv)
    print(f'load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores')
    t0 = time.perf_counter()
    modes = track_modes(TrackParams(**merge_params(None)['track']))
    print(f'track modes (once per parameter set): {time.perf_counter() - t0:.2f} s, '
          f'{modes.n_modes} modes below {modes.params.max_mode_hz:.0f} Hz')
    oversample = merge_params(None)['numerics']['oversample']
    for kmh in (28.0, 36.0):
        v = kmh / 3.6
        half = 0.5 * args.seconds * v
        best = best_cpu = float('inf')
        for _ in range(args.repeat):
            t, c = time.perf_counter(), time.process_time()
            r = synthesize_passage('type1', v, 'facing', before_m=half, after_m=half)
            best = min(best, time.perf_counter() - t)
            best_cpu = min(best_cpu, time.process_time() - c)
        dur = r.aba_mps2.size / r.fs_hz
        steps = r.aba_mps2.size * oversample
        print(f'{kmh:.0f} km/h: {dur:.2f} s passage ({2 * half:.1f} m, {steps} Newmark steps at '
              f'{r.fs_hz * oversample / 1e3:.1f} kHz) in {best:.2f} s = {best / dur:.2f} x real time '
              f'({best / steps * 1e6:.1f} us/step); CPU {best_cpu:.2f} s = {best_cpu / dur:.2f} x real time')
    print(f'load average after: {os.getloadavg()[0]:.2f}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
