#!/usr/bin/env python3
"""Batch localizer speed (issue 19): `batch.localize_bag` on recorded runs, CPU time per core as a
multiple of real time, against a named baseline: the same package at another git revision
(default `BASELINE_REV`), with the bag reader of that revision, loaded in this process under
other names. Also checks that both give the same passages: every field, strings
and integers (sample indices, flags) equal, floats and arrays within `--tolerance` (default 1e-9:
the filter inverts its 1x1/2x2 innovation covariances in closed form, which rounds the last bits
differently from LAPACK), and prints where the time goes: the stages timed alone (reading the
four topics, + CDR to records, + the localizer core) and cProfile's top functions by own time.

    source tools/env.sh
    crossing-sim route SCENARIO.yaml --bag RUN --register REG.csv      # e.g. scenario_benchmark.yaml
    python src/crossing_detector/benchmarks/bench_batch.py RUN --register REG.csv [RUN2 ...] [--baseline REV]
"""
from __future__ import annotations

import argparse
import cProfile
import importlib
import io
import os
import pstats
import re
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[3]
BASELINE_REV = 'fff0813'          # main with issue 16's second filter round, before this speed work


def load_baseline(rev: str, work: Path):
    """`crossing_detector.batch` at git revision `rev`, imported as `crossing_detector_<rev>.batch`,
    with the bag reader of that revision too (`aba_acquisition` as `aba_acquisition_<rev>`, the
    baseline's imports of it rewritten), so the baseline reads bags as it did then."""
    names = {'crossing_detector': f'crossing_detector_{rev}', 'aba_acquisition': f'aba_acquisition_{rev}'}
    for pkg, name in names.items():
        tar = subprocess.run(['git', '-C', str(ROOT), 'archive', rev, f'src/{pkg}/{pkg}'],
                             check=True, capture_output=True).stdout
        with tarfile.open(fileobj=io.BytesIO(tar)) as t:
            t.extractall(work, filter='data')
        (work / 'src' / pkg / pkg).rename(work / name)
    for path in (work / names['crossing_detector']).rglob('*.py'):
        text = path.read_text()
        path.write_text(re.sub(r'\b(from|import) aba_acquisition\b', rf'\1 {names["aba_acquisition"]}', text))
    sys.path.insert(0, str(work))
    return importlib.import_module(f'{names["crossing_detector"]}.batch')


def cpu_s(fn, repeat: int) -> tuple[float, list]:
    """Best CPU time of `repeat` calls of `fn` (after one warm-up call) and the last result."""
    out = fn()
    best = float('inf')
    for _ in range(repeat):
        c0 = time.process_time()
        out = fn()
        best = min(best, time.process_time() - c0)
    return best, out


def differences(a: list, b: list, tolerance: float) -> list[str]:
    """Fields in which two passage lists differ (floats beyond `tolerance`, arrays elementwise)."""
    if len(a) != len(b):
        return [f'{len(a)} vs {len(b)} passages']
    out = []
    for i, (p, q) in enumerate(zip(a, b)):
        for name, u in vars(p).items():
            v = getattr(q, name)
            if isinstance(u, np.ndarray):
                same = u.shape == v.shape and bool(np.all(np.abs(u.astype(float) - v.astype(float)) <= tolerance))
            elif isinstance(u, float):
                same = abs(u - v) <= tolerance
            else:
                same = u == v
            if not same:
                out.append(f'passage {i} ({p.crossing_id} {p.channel_name}) {name}: {u!r} vs {v!r}')
    return out


def stages(bag: Path, register, repeat: int) -> str:
    """CPU time of reading the localizer's topics (as the batch path reads them: ABA chunks with an
    index record left compressed), of that plus CDR to records, and of the whole batch path, each
    alone (best of `repeat`): reading, records and core by difference; the core includes the
    decompression of the ABA chunks the windows cut into (counted)."""
    from aba_acquisition.bag import read_messages
    from aba_acquisition.bag.block_index import DeferredChunk
    from crossing_detector.batch import TOPICS, iter_bag_inputs, localize_bag
    names = [topic for topic, _ in TOPICS.values()]
    read, _ = cpu_s(lambda: sum(1 for _ in read_messages(bag, topics=names, views=True, deferred=True)), repeat)
    inputs, _ = cpu_s(lambda: sum(1 for _ in iter_bag_inputs(bag)), repeat)
    whole, _ = cpu_s(lambda: localize_bag(bag, register), repeat)
    DeferredChunk.decompressions = 0
    localize_bag(bag, register)
    touched = DeferredChunk.decompressions
    deferred = f' ({touched} ABA chunks of their own decompressed for windows)' if touched else ''
    return (f'{bag.name}: read {read:.3f} s, + CDR to records {inputs - read:.3f} s, '
            f'+ localizer core {whole - inputs:.3f} s = {whole:.3f} s{deferred}')


def profile(fn, top: int) -> str:
    prof = cProfile.Profile()
    prof.enable()
    fn()
    prof.disable()
    s = io.StringIO()
    pstats.Stats(prof, stream=s).sort_stats('tottime').print_stats(top)
    return s.getvalue()


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('bags', nargs='+', type=Path)
    ap.add_argument('--register', type=Path, required=True, action='append',
                    help='register CSV, once for all bags or once per bag')
    ap.add_argument('--baseline', default=BASELINE_REV, help=f'git revision of the baseline (default {BASELINE_REV})')
    ap.add_argument('--repeat', type=int, default=2)
    ap.add_argument('--tolerance', type=float, default=1e-9, help='on floats and arrays (default 1e-9)')
    ap.add_argument('--profile', type=int, default=25, help='top functions to print (0: no profile)')
    args = ap.parse_args()
    if len(args.register) not in (1, len(args.bags)):
        ap.error('give --register once, or once per bag')
    from aba_acquisition.bag import bag_info
    from crossing_detector.batch import iter_bag_inputs, localize_bag
    from crossing_detector.register import load_register
    with tempfile.TemporaryDirectory() as tmp:
        base = load_baseline(args.baseline, Path(tmp))
        ok = True
        rows = []
        for k, bag in enumerate(args.bags):
            reg_path = args.register[min(k, len(args.register) - 1)]
            new_reg = load_register(reg_path)
            old_reg = importlib.import_module(base.__name__.rsplit('.', 1)[0] + '.register').load_register(reg_path)
            info = bag_info(bag)
            n_ch = len(next(r for kind, r in iter_bag_inputs(bag) if kind == 'aba').channels)
            t_new, new = cpu_s(lambda: localize_bag(bag, new_reg), args.repeat)
            t_old, old = cpu_s(lambda: base.localize_bag(bag, old_reg), args.repeat)
            diff = differences(old, new, args.tolerance)
            ok = ok and not diff
            rows.append((bag.name, n_ch, info.duration_s, len(new), t_old, t_new, diff))
        print(f'\nbaseline: git {args.baseline}; CPU time, best of {args.repeat}; load average '
              f'{os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs')
        print('| run | channels | recorded [s] | passages | baseline [s] | x real time | now [s] | x real time '
              '| speed-up | same passages |')
        print('|---|---|---|---|---|---|---|---|---|---|')
        for name, n_ch, span, n, t_old, t_new, diff in rows:
            same = 'yes' if not diff else f'NO ({len(diff)})'
            print(f'| {name} | {n_ch} | {span:.1f} | {n} | {t_old:.3f} | {span / t_old:.0f} | {t_new:.3f} | '
                  f'{span / t_new:.0f} | {t_old / t_new:.2f} | {same} |')
        for *_, diff in rows:
            for line in diff[:10]:
                print('  ', line)
        print(f'\nstages, each timed alone (CPU, best of {args.repeat}; load average {os.getloadavg()[0]:.1f}):')
        for k, bag in enumerate(args.bags):
            print(stages(bag, load_register(args.register[min(k, len(args.register) - 1)]), args.repeat))
        if args.profile:
            bag, reg = args.bags[-1], load_register(args.register[-1])
            print(f'\nprofile of the current batch path on {bag.name}:')
            print(profile(lambda: localize_bag(bag, reg), args.profile))
    return 0 if ok else 1


if __name__ == '__main__':
    sys.exit(main())
