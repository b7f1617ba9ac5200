#!/usr/bin/env python3
"""Crossing-verdict benchmark (issue 15): the shipped 60-crossing route over several seeds through
the batch path, scored against the truth; prints per-seed and total rates.

    source tools/env.sh && python tools/benchmark_crossings.py [--seeds 1 2 3 4 5] [--out out/bench]
        [--calibration-scenario src/crossing_sim_bridge/config/scenario_calibration.yaml]

Per seed a derived scenario (`base: scenario_benchmark.yaml`) takes that seed and re-draws the
crossings' states (40 nominal, 8 type 1, 8 type 2, 4 repaired) and orientations at random; the
route, its curves, the 26-40 km/h speed profile and the GPS outage stay. Every step is one of the
suite's tools: `crossing-sim route` (bag + truth + register), `crossing-batch` (localizer and
detector, --json and --crossings-json), `crossing-score`. The calibration comes from the given
calibration scenario through `crossing-sim route`, `crossing-batch`, `crossing-calibrate`.
Both runs of `crossing-batch` get the line's tightest curve (`--min-curve-radius-m`, the localizer's
`fusion.min_curve_radius_m`, an infrastructure fact like the register): the benchmark line's curves
are R 1400-2000 m, and with the localizer's default of R 150 m (any line) the 40 s tunnel's
passages are flagged `position_uncertain` and not assessed (docs/localizer.md).
It lives in tools/ because it drives both packages (crossing_detector does not import the
simulation).
"""
from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
CONFIG = ROOT / 'src' / 'crossing_sim_bridge' / 'config'


def tool(*cmd) -> str:
    proc = subprocess.run([str(c) for c in cmd], capture_output=True, text=True)
    if proc.returncode != 0:
        sys.exit(f'benchmark: {cmd[0]} failed ({proc.returncode}): {proc.stderr.strip()[-400:]}')
    return proc.stdout


def line_params(out: Path, min_curve_radius_m: float) -> Path:
    """The localizer parameters of the benchmark line (a `--params-file` for crossing-batch)."""
    path = out / 'line_params.yaml'
    path.write_text(yaml.safe_dump({'localizer_node': {'ros__parameters': {
        'fusion': {'min_curve_radius_m': float(min_curve_radius_m)}}}}))
    return path


def calibrate(out: Path, scenario: Path, params: Path) -> Path:
    cal = out / 'calibration.yaml'
    tool('crossing-sim', 'route', scenario, '--bag', out / 'cal_raw', '--register', out / 'cal_register.csv')
    tool('crossing-batch', out / 'cal_raw', '--register', out / 'cal_register.csv', '--run-id', 'calibration',
         '--params', params, '--out-bag', out / 'cal_passages', '--quiet')
    print(tool('crossing-calibrate', '--bag', out / 'cal_passages', '--out', cal), end='')
    return cal


def seed_scenario(out: Path, base: Path, seed: int) -> Path:
    doc = yaml.safe_load(base.read_text())
    rng = np.random.default_rng([15, seed])
    states = [c['state'] for c in doc['crossings']]
    rng.shuffle(states)
    crossings = [{'id': c['id'], 'state': s, 'orientation': str(rng.choice(['facing', 'trailing']))}
                 for c, s in zip(doc['crossings'], states)]
    path = out / f'scenario_seed{seed}.yaml'
    path.write_text(yaml.safe_dump({'base': str(base), 'name': f'benchmark_seed{seed}', 'seed': seed,
                                    'crossings': crossings}, sort_keys=False))
    return path


def run_seed(out: Path, base: Path, seed: int, calibration: Path, params: Path) -> dict:
    d = out / f'seed{seed}'
    d.mkdir(parents=True, exist_ok=True)
    scn = seed_scenario(d, base, seed)
    tool('crossing-sim', 'route', scn, '--bag', d / 'raw', '--truth', d / 'truth.json',
         '--register', d / 'register.csv')
    tool('crossing-batch', d / 'raw', '--register', d / 'register.csv', '--calibration', calibration,
         '--params', params, '--run-id', f'seed{seed}', '--json', d / 'assessments.json',
         '--crossings-json', d / 'crossings.json', '--quiet')
    tool('crossing-score', '--truth', d / 'truth.json', '--assessments', d / 'assessments.json',
         '--crossings', d / 'crossings.json', '--json', d / 'score.json')
    return json.loads((d / 'score.json').read_text())


def reliability(out: Path, seeds: list[int]) -> None:
    """Is the confidence a probability? Verdicts binned by confidence: share right per bin."""
    from crossing_detector.cli_score import _typed_right
    conf, right = [], []
    for seed in seeds:
        d = out / f'seed{seed}'
        state = {c['id']: c['state'] for c in json.loads((d / 'truth.json').read_text())['crossings']}
        for v in json.loads((d / 'crossings.json').read_text()):
            if v['verdict'] != 'not_assessed':
                conf.append(v['confidence'])
                right.append(_typed_right(state[v['crossing_id']], v['verdict']))
    c, r = np.array(conf), np.array(right, dtype=float)
    print('confidence bin   verdicts  mean confidence  share right')
    for lo, hi in ((0.0, 0.7), (0.7, 0.9), (0.9, 0.99), (0.99, 1.01)):
        m = (c >= lo) & (c < hi)
        if m.any():
            print(f'{lo:4.2f}-{min(hi, 1.0):4.2f}      {m.sum():8d}  {c[m].mean():15.3f}  {r[m].mean():11.3f}')


def pct(a: int, b: int) -> str:
    return f'{100.0 * a / b:5.1f} % ({a}/{b})' if b else '-'


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--seeds', type=int, nargs='+', default=[1, 2, 3, 4, 5])
    ap.add_argument('--out', default=str(ROOT / 'out' / 'benchmark_crossings'))
    ap.add_argument('--scenario', default=str(CONFIG / 'scenario_benchmark.yaml'))
    ap.add_argument('--calibration-scenario', default=str(CONFIG / 'scenario_calibration.yaml'))
    ap.add_argument('--calibration', help='use this calibration file instead of making one')
    ap.add_argument('--min-curve-radius-m', type=float, default=1000.0,
                    help="the line's tightest curve for the localizer (fusion.min_curve_radius_m) [m]")
    args = ap.parse_args(argv)
    out = Path(args.out)
    if out.exists() and any(out.iterdir()):
        sys.exit(f'benchmark: {out} is not empty; give a new --out')
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.monotonic()
    params = line_params(out, args.min_curve_radius_m)
    cal = Path(args.calibration) if args.calibration else calibrate(out, Path(args.calibration_scenario).resolve(),
                                                                    params)
    scores = [run_seed(out, Path(args.scenario).resolve(), s, cal, params) for s in args.seeds]
    head = f'{"seed":>4} {"wheels found":>12} {"leading FA":>18} {"rear FA":>18} {"crossing FA/100 nom":>20} ' \
           f'{"degraded typed right":>22} {"missed":>6}'
    print(head)
    tot = {k: 0 for k in ('lf', 'ln', 'rf', 'rn', 'cf', 'cn', 'dr', 'dn', 'm', 'found', 'exp', 'exact')}
    for seed, s in zip(args.seeds, scores):
        lw, rw = s['per_wheel'].get('leading', {}), s['per_wheel'].get('rear', {})
        row = dict(lf=lw.get('false_alarms', 0), ln=lw.get('nominal_passages', 0), rf=rw.get('false_alarms', 0),
                   rn=rw.get('nominal_passages', 0), cf=s['false_alarms'], cn=s['nominal_crossings'],
                   dr=s['degraded_typed_right'], dn=s['degraded_crossings'], m=s['detections_missed'],
                   found=s['passages_found'], exp=s['passages_expected'], exact=s['degraded_exact'])
        for k in tot:
            tot[k] += row[k]
        print(f'{seed:>4} {row["found"]:>5}/{row["exp"]:<6} '
              f'{pct(row["lf"], row["ln"]):>18} {pct(row["rf"], row["rn"]):>18} '
              f'{100.0 * row["cf"] / max(row["cn"], 1):>12.1f} ({row["cf"]}/{row["cn"]}) '
              f'{pct(row["dr"], row["dn"]):>22} {row["m"]:>6}')
    print(f'{"all":>4} {tot["found"]:>5}/{tot["exp"]:<6} '
          f'{pct(tot["lf"], tot["ln"]):>18} {pct(tot["rf"], tot["rn"]):>18} '
          f'{100.0 * tot["cf"] / max(tot["cn"], 1):>12.1f} ({tot["cf"]}/{tot["cn"]}) '
          f'{pct(tot["dr"], tot["dn"]):>22} {tot["m"]:>6}')
    print(f'degraded crossings with exactly the expected verdict (repaired -> type1): {pct(tot["exact"], tot["dn"])}')
    reliability(out, args.seeds)
    print(f'benchmark: {len(args.seeds)} seeds in {time.monotonic() - t0:.0f} s; outputs in {out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
