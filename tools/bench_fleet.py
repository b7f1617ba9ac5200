#!/usr/bin/env python3
"""Fleet benchmark: an archive of simulated runs (the short scenario, 8 channels, other seeds)
through `crossing-fleet` with 1 and 2 Dask workers; prints the throughput per worker, the
scaling ratio, the batch path's speed per core against the per-message path, the PostgreSQL vs
SQLite write rate, and whether SQLite/1 worker, SQLite/2 workers and PostgreSQL/2 workers stored
the same crossing histories (every wheel row, crossing verdict and crossing state).

    source tools/env.sh && python tools/bench_fleet.py [--runs 20] [--work DIR]
"""
from __future__ import annotations

import argparse
import dataclasses
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SCENARIO = ROOT / 'src' / 'crossing_sim_bridge' / 'config' / 'scenario_short.yaml'
CALIBRATION = ROOT / 'bags' / 'sample_short_calibration.yaml'


def make_archive(work: Path, runs: int) -> tuple[Path, Path]:
    archive, register = work / 'archive', work / 'register.csv'
    for i in range(runs):
        bag = archive / f'coach{i % 2}' / f'bench-{i:02d}'
        if bag.exists():
            continue
        scenario = work / f'bench-{i:02d}.yaml'
        scenario.write_text(f'base: {SCENARIO}\nname: bench-{i:02d}\nseed: {1000 + i}\n'
                            f'start_time: "2026-04-{1 + i % 28:02d}T{8 + i // 28:02d}:00:00Z"\n')
        bag.parent.mkdir(parents=True, exist_ok=True)
        subprocess.run(['crossing-sim', 'route', str(scenario), '--bag', str(bag), '--register', str(register),
                        '--cache-dir', str(work / 'cache')], check=True, capture_output=True)
        print(f'  simulated {bag.name}', file=sys.stderr)
    return archive, register


SUMMARY = re.compile(r'in ([\d.]+) s wall on (\d+) workers .*task CPU ([\d.]+) s')


def fleet(archive: Path, register: Path, db: str, workers: int) -> tuple[float, float, float]:
    """(wall of the whole command, wall of the processing, task CPU) [s] of one crossing-fleet run."""
    t0 = time.perf_counter()
    proc = subprocess.run(['crossing-fleet', str(archive), '--register', str(register), '--calibration',
                           str(CALIBRATION), '--db', db, '--workers', str(workers)], capture_output=True, text=True)
    total = time.perf_counter() - t0
    match = SUMMARY.search(proc.stderr)
    if proc.returncode != 0 or match is None or int(match.group(2)) != workers:
        raise SystemExit(proc.stderr)
    return total, float(match.group(1)), float(match.group(3))


def histories(url: str) -> tuple:
    """Every stored wheel row, crossing verdict and crossing state."""
    from crossing_detector.crossing_db import CrossingStore
    from crossing_detector.health_db import HealthDB
    with HealthDB(url) as db:
        store = CrossingStore(db)
        return ({c: [dataclasses.astuple(r) for r in db.history(c)] for c in db.crossing_ids()},
                store.verdicts(), store.states())


def batch_speed(bag: Path, register_path: Path) -> tuple[float, float, float]:
    """(recorded s, CPU s of the batch path, CPU s of the per-message path) of one run."""
    from aba_acquisition.bag import bag_info, decode, normalize_topic, read_messages
    from crossing_detector.batch import localize_bag
    from crossing_detector.localizer import Localizer
    from crossing_detector.localizer_input import TOPICS, handle
    from crossing_detector.register import load_register
    register = load_register(register_path)
    localize_bag(bag, register)                                   # imports, caches
    c0 = time.process_time()
    localize_bag(bag, register)
    fast = time.process_time() - c0
    kind_of = {normalize_topic(t): k for k, (t, _) in TOPICS.items()}
    c0 = time.process_time()
    core = Localizer(register)
    for m in read_messages(bag, topics=list(kind_of)):
        handle(core, kind_of[m.topic], decode(m.msgtype, m.cdr))
    core.flush()
    slow = time.process_time() - c0
    return bag_info(bag).duration_s, fast, slow


def write_rates(url_sqlite: str, url_pg: str, job, records, verdicts, n_runs: int
                ) -> dict[str, tuple[float, float, float]]:
    """Per store: wheel records/s with one transaction per record, records/s with one per run
    (`append_run`), and runs/s as crossing-fleet writes them (`fleet.store_run`: the wheel rows,
    the run's crossing verdicts and the states of its crossings, one transaction)."""
    from crossing_detector.fleet import store_run
    from crossing_detector.health_db import HealthDB, RunKey
    out = {}
    for name, url in (('SQLite', url_sqlite), ('PostgreSQL', url_pg)):
        with HealthDB(url) as db:
            t0 = time.perf_counter()
            n = 0
            for k in range(n_runs):
                for r in records:
                    db.append(dataclasses.replace(r, run_id=f'single-{k}'))
                    n += 1
            single = n / (time.perf_counter() - t0)
            t0 = time.perf_counter()
            for k in range(n_runs):
                db.append_run(RunKey(f'run-{k}', 'bench', '', '', ''),
                              [dataclasses.replace(r, run_id=f'run-{k}') for r in records])
            batched = n / (time.perf_counter() - t0)
            t0 = time.perf_counter()
            day_ns = 86400 * 10**9
            for k in range(n_runs):       # one run a day: each run adds to the crossings' histories
                store_run(db, job, RunKey(f'fleet-{k}', 'bench', '', '', ''),
                          [dataclasses.replace(r, run_id=f'fleet-{k}', stamp_ns=r.stamp_ns + k * day_ns)
                           for r in records],
                          [dataclasses.replace(v, run_id=f'fleet-{k}', stamp_ns=v.stamp_ns + k * day_ns)
                           for v in verdicts], 'bench', 0.0)
            runs = n_runs / (time.perf_counter() - t0)
        out[name] = (single, batched, runs)
    return out


def state_update_s(n_runs: int) -> tuple[float, float]:
    """CPU s of one crossing's state over `n_runs` runs (`crossing_db.crossing_state`, running
    sums) and of recombining the rows of every prefix (`crossing_db._combined`), which is what
    the change detection did per run before."""
    import math

    import numpy as np
    from crossing_detector.assess import DetectorConfig
    from crossing_detector.crossing_db import _combined, crossing_state
    rng = np.random.default_rng(3)
    x = np.column_stack([np.log(0.5) + rng.normal(0, 0.05, n_runs), np.full(n_runs, math.log(0.2)),
                         np.full(n_runs, math.log(0.05))])
    rows = [{'run_id': f'r{k}', 'crossing_id': 'X', 'stamp_ns': k * 86400 * 10**9, 'verdict': 'nominal',
             'latitude_deg': 52.0, 'longitude_deg': 5.0,
             **{f'log_mean_{q + 1}': float(x[k, q]) for q in range(3)},
             **{f'log_stderr_{q + 1}': 0.1 for q in range(3)}} for k in range(n_runs)]
    c0 = time.process_time()
    crossing_state(rows, DetectorConfig())
    fast = time.process_time() - c0
    c0 = time.process_time()
    for k in range(1, n_runs):
        _combined(rows[:k])
    return fast, time.process_time() - c0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--runs', type=int, default=20)
    ap.add_argument('--work', type=Path, default=Path(tempfile.gettempdir()) / 'aba-bench-fleet')
    args = ap.parse_args()
    args.work.mkdir(parents=True, exist_ok=True)
    print(f'archive of {args.runs} simulated runs in {args.work}', file=sys.stderr)
    archive, register = make_archive(args.work, args.runs)
    from aba_acquisition.bag import bag_info
    from crossing_detector.fleet import discover_runs, localize_and_assess, make_job
    from crossing_detector.cli_batch import load_settings
    from crossing_detector.pg_local import LocalPostgres
    from crossing_detector.register import load_register
    bags = discover_runs([archive])[:args.runs]
    recorded_s = sum(bag_info(b).duration_s for b in bags)
    rows = []
    with LocalPostgres() as pg:
        results = {}
        for workers, store in ((1, 'sqlite'), (2, 'sqlite'), (2, 'postgresql')):
            if store == 'sqlite':
                for old in args.work.glob(f'fleet-{workers}.sqlite*'):
                    old.unlink()
                db = str(args.work / f'fleet-{workers}.sqlite')
            else:
                db = pg.create_database(f'fleet{workers}')
            total, wall, cpu = fleet(archive, register, db, workers)
            results[(workers, store)] = (db, wall)
            rows.append((workers, store, total, wall, recorded_s / wall, recorded_s / wall / workers, recorded_s / cpu))
        h = {k: histories(db) for k, (db, _) in results.items()}
        same_workers = h[(1, 'sqlite')] == h[(2, 'sqlite')]
        same_stores = h[(2, 'sqlite')] == h[(2, 'postgresql')]
        n_rows = sum(len(v) for v in h[(1, 'sqlite')][0].values())
        n_verdicts, n_states = len(h[(1, 'sqlite')][1]), len(h[(1, 'sqlite')][2])
        st = load_settings(None, str(register), str(CALIBRATION))
        job = make_job(st, load_register(register), '')
        records, verdicts = localize_and_assess(bags[0], job, 'bench')
        for old in args.work.glob('rates.sqlite*'):
            old.unlink()
        rates = write_rates(str(args.work / 'rates.sqlite'), pg.create_database('rates'), job, records, verdicts,
                            50)
    span, fast, slow = batch_speed(bags[0], register)
    states = {n: state_update_s(n) for n in (100, 1000, 3000)}

    print(f'\nfleet: {len(bags)} runs, {recorded_s:.0f} s of 8-channel recording, {n_rows} passages, '
          f'{n_verdicts} crossing verdicts and {n_states} crossing states stored; '
          f'load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs')
    print('| workers | store | command [s] | processing wall [s] | throughput [x real time] | per worker | '
          'per core (task CPU) |')
    print('|---|---|---|---|---|---|---|')
    for workers, store, total, wall, thr, per, core in rows:
        print(f'| {workers} | {store} | {total:.1f} | {wall:.1f} | {thr:.0f} | {per:.0f} | {core:.0f} |')
    print(f'scaling ratio 2 workers / 1 worker (SQLite, processing wall): {rows[1][4] / rows[0][4]:.2f}')
    print(f'same crossing histories: 1 vs 2 workers {same_workers}; SQLite vs PostgreSQL {same_stores}')
    print(f'\nbatch path, one run ({span:.1f} s, 8 channels), CPU time: {fast:.3f} s = {span / fast:.0f}x real time '
          f'per core; per-message path {slow:.3f} s = {span / slow:.0f}x')
    print(f'\n| store | wheel records/s, one transaction each | wheel records/s, one transaction per run '
          f'({len(records)}) | runs/s as crossing-fleet writes them ({len(records)} wheel rows, {len(verdicts)} '
          'crossing verdicts and states) |')
    print('|---|---|---|---|')
    for name, (single, batched, runs) in rates.items():
        print(f'| {name} | {single:.0f} | {batched:.0f} | {runs:.1f} |')
    print('\n| runs of one crossing | its state over runs, CPU [s] | recombining every prefix (before) [s] |')
    print('|---|---|---|')
    for n, (state_s, prefix_s) in states.items():
        print(f'| {n} | {state_s:.3f} | {prefix_s:.3f} |')
    return 0 if same_workers and same_stores else 1


if __name__ == '__main__':
    sys.exit(main())
