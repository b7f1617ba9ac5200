"""`crossing-fleet ARCHIVE... --register R [--calibration C] [--params P] --db URL
[--workers N | --scheduler tcp://HOST:PORT]`: every run of an archive as Dask tasks.

An embedded `distributed.LocalCluster` (N worker processes, one thread each) by default, an
existing Dask cluster by its scheduler address; the workers write the health store themselves
(a file path/``sqlite:///`` for workers on this machine, ``postgresql://...`` for any cluster),
and must see the bags at the same paths. A run already processed with the same software
version, calibration, register and settings adds nothing; a failed run is reported and the
others go on; a damaged bag is processed up to what could be recovered and its line says what
was lost (exit code 1 when any run failed or was damaged, 2 when nothing could start).

`crossing-fleet diff --db URL --from VERSION_A --to VERSION_B`: the passages whose verdict or
level changed between two processings of the same runs, the crossing passes whose crossing
verdict, level or confidence changed, and the crossings whose state over those runs changed,
with the values.
"""
from __future__ import annotations

import argparse
import logging
import sys
import time
from typing import Sequence

from . import SOFTWARE_VERSION

PROG = 'crossing-fleet'


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=PROG, description=__doc__.split('\n\n')[0],
                                epilog=f'{PROG} diff --db URL --from A --to B: what changed between two versions')
    p.add_argument('archives', nargs='+', help='archive folders (any depth) or bags')
    p.add_argument('--register', help='crossing register (.csv/.geojson); default: localizer_node.register_path')
    p.add_argument('--calibration', help='calibration file; default: detector_node.calibration_file')
    p.add_argument('--params', help='ROS 2 parameter file (localizer_node, detector_node sections)')
    p.add_argument('--db', required=True, help='health store: a file path, sqlite:///PATH or postgresql://...')
    where = p.add_mutually_exclusive_group()
    where.add_argument('--workers', type=int, default=None, help='embedded LocalCluster workers (default: CPUs)')
    where.add_argument('--scheduler', help='address of an existing Dask scheduler, e.g. tcp://10.0.0.5:8786')
    p.add_argument('--version-tag', default='',
                   help='appended to the software version stored (e.g. the name of a threshold change), '
                        'so this processing can be compared with `diff`')
    p.add_argument('--connect-timeout-s', type=float, default=10.0, help='scheduler connect timeout')
    return p


def build_diff_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog=f'{PROG} diff', description='passages whose verdict or level changed '
                                'between two software versions of the same runs')
    p.add_argument('--db', required=True, help='health store: a file path, sqlite:///PATH or postgresql://...')
    p.add_argument('--from', dest='version_a', required=True, help='software version before')
    p.add_argument('--to', dest='version_b', required=True, help='software version after')
    p.add_argument('--confidence-tol', type=float, default=None,
                   help='a crossing verdict whose confidence moved by more than this is listed '
                        '(default crossing_db.CONFIDENCE_TOL, 0.01)')
    return p


def _client(args):
    """(client, cluster or None): the embedded LocalCluster or a connection to `--scheduler`."""
    from distributed import Client, LocalCluster
    if args.scheduler:
        try:
            return Client(args.scheduler, timeout=f'{args.connect_timeout_s}s'), None
        except (OSError, TimeoutError) as exc:
            raise ConnectionError(f'Dask scheduler {args.scheduler} unreachable: {exc}') from None
    import os
    workers = args.workers if args.workers is not None else (os.cpu_count() or 1)
    if workers < 1:
        raise ValueError(f'--workers must be >= 1, got {workers}')
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=None,
                           silence_logs=logging.ERROR)
    return Client(cluster), cluster


def _line(i: int, n: int, r) -> str:
    head = f'[{i}/{n}] {r.run_id or r.bag}'
    if r.status == 'failed':
        return f'{head}: FAILED: {r.error} ({r.bag})'
    if r.status == 'skipped':
        if r.error:
            return f'{head}: skipped, warning: {r.error} ({r.bag})'
        return f'{head}: skipped (already processed with this version, calibration, register and settings)'
    speed = r.recording_s / r.cpu_s if r.cpu_s > 0 else float('inf')
    line = (f'{head}: {r.passages} passages ({r.assessed} assessed), {r.crossings} crossing verdicts '
            f'({r.degraded} degraded), {r.recording_s:.0f} s recorded in {r.wall_s:.1f} s '
            f'({speed:.0f}x real time per core)')
    return line + (f'; DAMAGED bag, its intact part processed, lost: {r.damage}' if r.damage else '')


def run_fleet(args) -> int:
    from .cli_batch import load_settings
    from .fleet import RunResult, discover_runs, make_job, process_run, summarize, warm_up
    from .health_db import HealthDB
    from .register import load_register
    st = load_settings(args.params, args.register, args.calibration)
    register = load_register(st.register_path)
    for w in register.warnings:
        print(f'{PROG}: warning: {w}', file=sys.stderr)
    bags = discover_runs(args.archives)
    HealthDB(args.db).close()          # reachable, schema created/upgraded once before the workers
    version = SOFTWARE_VERSION + (f'+{args.version_tag}' if args.version_tag else '')
    job = make_job(st, register, args.db, version)
    client, cluster = _client(args)
    results: list[RunResult] = []
    try:
        from distributed import as_completed
        client.run(warm_up)                  # imports on every worker before the clock starts
        t0 = time.perf_counter()
        workers = len(client.scheduler_info().get('workers', {}))
        print(f'{PROG}: {len(bags)} runs on {workers} Dask workers ({client.scheduler.address}), '
              f'software version {version}', file=sys.stderr)
        futures = {client.submit(process_run, str(b), job, pure=False): b for b in bags}
        for fut in as_completed(futures):
            try:
                r = fut.result()
            except Exception as exc:   # noqa: BLE001 -- a lost worker: report the run, go on
                r = RunResult(str(futures[fut]), '', 'failed', error=f'{type(exc).__name__}: {exc}')
            results.append(r)
            print(_line(len(results), len(bags), r), file=sys.stderr, flush=True)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    wall = time.perf_counter() - t0
    bags_of: dict[str, list[str]] = {}
    for r in results:
        if r.status == 'done':
            bags_of.setdefault(r.run_id, []).append(r.bag)
    for run_id, paths in bags_of.items():
        if len(paths) > 1:
            print(f'{PROG}: warning: run id {run_id!r} in {len(paths)} bags ({", ".join(sorted(paths))}): '
                  'their passages are stored under one run', file=sys.stderr)
    s = summarize(results)
    rate = s['recording_s'] / wall if wall > 0 else 0.0
    print(f'{PROG}: {s["done"]} done ({s["damaged"]} from damaged bags), {s["skipped"]} skipped, '
          f'{s["failed"]} failed; {s["passages"]} passages, {s["crossings"]} crossing verdicts '
          f'({s["degraded"]} degraded); '
          f'{s["recording_s"]:.0f} s of recording in {wall:.1f} s wall on {workers} workers '
          f'({rate:.0f}x real time, {rate / max(workers, 1):.0f}x per worker); task CPU {s["cpu_s"]:.1f} s '
          f'({s["recording_s"] / s["cpu_s"] if s["cpu_s"] > 0 else 0:.0f}x real time per core)', file=sys.stderr)
    print(f'{PROG}: {_states_line(args.db)}', file=sys.stderr)
    return 1 if s['failed'] or s['damaged'] else 0


def _states_line(url: str) -> str:
    """The crossing states now in the store, counted by verdict (`crossing-report` shows them)."""
    from collections import Counter

    from .crossing_db import CrossingStore
    with CrossingStore(url, read_only=True) as store:
        states = store.states()
    counts = Counter(st['verdict'] for st in states)
    parts = ', '.join(f'{n} {v}' for v, n in sorted(counts.items(), key=lambda kv: (-kv[1], kv[0])))
    return f'crossing states in the store: {len(states)} crossings ({parts or "none"})'


def _fmt(v) -> str:
    if v is None:
        return '-'
    if isinstance(v, bool):
        return 'yes' if v else 'no'
    if isinstance(v, float):
        return f'{v:.2f}'
    return str(v)


def _pair(a, b, name: str, fmt=_fmt) -> str:
    """'before -> after' of one field of two rows (dicts or objects); 'absent' for a missing side."""
    def one(x) -> str:
        if x is None:
            return 'absent'
        return fmt(x[name] if isinstance(x, dict) else getattr(x, name))
    return f'{one(a)} -> {one(b)}'


def _level(v) -> str:
    from .evaluation import LEVEL_NAMES
    return '-' if v is None else LEVEL_NAMES.get(v, str(v))


def _confidence(v) -> str:
    return '-' if v is None else f'{v:.3f}'


def run_diff(args) -> int:
    from .crossing_db import CONFIDENCE_TOL, CrossingStore, diff_crossing_versions
    from .health_db import HealthDB, diff_versions
    tol = CONFIDENCE_TOL if args.confidence_tol is None else args.confidence_tol
    if not tol >= 0:
        raise ValueError(f'--confidence-tol must be >= 0, got {tol}')
    span = f'from {args.version_a!r} to {args.version_b!r}'
    with HealthDB(args.db) as db:
        changes = diff_versions(db, args.version_a, args.version_b)
        store = CrossingStore(db)
        stored = store.software_versions()
        missing = [v for v in (args.version_a, args.version_b) if v not in stored]
        passes, states = ([], []) if missing else diff_crossing_versions(store, args.version_a, args.version_b, tol)
    print(f'{len(changes)} passages changed {span}')
    if changes:
        print('run\tcrossing\tchannel\ttime_ns\tlevel\ttype1\ttype2\ttype1_severity\ttype2_severity')
    for c in changes:
        a, b = c.before, c.after
        ref = a or b
        assert ref is not None   # a change has a before, an after or both
        print('\t'.join([c.run_id, c.crossing_id, c.channel_name, str(ref.stamp_ns), _pair(a, b, 'level', _level),
                         _pair(a, b, 'type1_detected'), _pair(a, b, 'type2_detected'),
                         _pair(a, b, 'type1_severity'), _pair(a, b, 'type2_severity')]))
    if missing:
        print(f'crossing verdicts: none stored by {", ".join(repr(v) for v in missing)} (processed before '
              f'crossing verdicts were stored): not compared')
        return 0
    print(f'{len(passes)} crossing verdicts changed {span} (confidence by more than {tol:g})')
    if passes:
        print('run\tcrossing\ttime_ns\tverdict\tconfidence\tlevel\tp_type1\tp_type2')
    for p in passes:
        row = p.before or p.after
        assert isinstance(row, dict)
        print('\t'.join([p.run_id, p.crossing_id, str(row['stamp_ns']), _pair(p.before, p.after, 'verdict'),
                         _pair(p.before, p.after, 'confidence', _confidence), _pair(p.before, p.after, 'level', _level),
                         _pair(p.before, p.after, 'p_type1'), _pair(p.before, p.after, 'p_type2')]))
    print(f'{len(states)} crossing states changed {span} (over the runs both processed)')
    if states:
        print('crossing\tstate\tconfidence\truns_in_state\tchange\ttrend_pct_per_30d')
    for st in states:
        print('\t'.join([st.crossing_id, _pair(st.before, st.after, 'verdict'),
                         _pair(st.before, st.after, 'confidence', _confidence),
                         _pair(st.before, st.after, 'runs_in_state'),
                         _pair(st.before, st.after, 'change', lambda v: v or 'none'),
                         _pair(st.before, st.after, 'trend_pct_per_30d')]))
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    diff = bool(argv) and argv[0] == 'diff'
    args = (build_diff_parser() if diff else build_parser()).parse_args(argv[1:] if diff else argv)
    try:
        return run_diff(args) if diff else run_fleet(args)
    except (OSError, ValueError, RuntimeError) as exc:
        text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        print(f'{PROG}: error: {text}', file=sys.stderr)
        return 2


if __name__ == '__main__':
    sys.exit(main())
