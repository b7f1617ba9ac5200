"""`aba-export RUN [--out BUNDLE]`: the run bundle that goes to the office.

From a run recorded by aba-record (a rosbag2 folder) and the health database, one folder (or,
with `--out NAME.tar.gz`, one archive of it) with

    passages/         MCAP bag of the run's crossings/passage, crossings/assessment and
                      crossings/health messages (copied byte for byte from the recording: the
                      windows the verdicts came from)
    health.sqlite     the run's rows of the health store (SQLite, or PostgreSQL by URL), as a
                      SQLite file of the same schema (crossing_detector.health_db)
    report.html       crossing-report of those rows and windows
    parameters.yaml, calibration.yaml, register.*   copies of the files the run was made with
    manifest.json     software version, those files with their sha256, coach, run id, start / end

Reprocessing: `crossing-batch BUNDLE/passages --recorded-passages --params BUNDLE/parameters.yaml
--calibration BUNDLE/calibration.yaml` gives the assessments of health.sqlite again. The raw ABA
stays on the coach: the bundle is a few hundred kB where the raw bag is ~0.8 MB per second.

The parameter file is the `--params-file` the recorder was started with (aba-bringup's profile,
kept in the bag's `aba_run` metadata as `params_files`) unless `--params` names one; the database,
calibration and register are its `detector_node.db_path`, `detector_node.calibration_file` and
`localizer_node.register_path` unless given. The bundle is written under a temporary name
beside BUNDLE and renamed when complete: an error leaves nothing behind and nothing is ever
overwritten.
"""
from __future__ import annotations

import argparse
import contextlib
import hashlib
import json
import os
import shutil
import sqlite3
import sys
import tarfile
import warnings
from dataclasses import dataclass
from datetime import datetime, UTC
from pathlib import Path
from typing import Any

from aba_acquisition import bag, topics
from aba_acquisition.msg_conv import stamp_to_ns
from aba_acquisition.params import load_node_params
from crossing_detector import SOFTWARE_VERSION
from crossing_detector.health_db import HealthDB, parse_db_url, redact_url

from . import __version__

BUNDLE_FORMAT = 'aba_status.run_bundle'
BUNDLE_VERSION = 1


@dataclass
class RunSources:
    """What a bundle is made from (paths resolved, existence checked)."""
    bag_dir: Path
    info: bag.BagInfo
    run: dict[str, str]                 # the recording's aba_run metadata
    params: Path
    db: str                             # health store address (HealthDB: a file or a URL)
    calibration: Path | None
    register: Path | None


def sha256(path: Path) -> str:
    with open(path, 'rb') as f:
        return hashlib.file_digest(f, 'sha256').hexdigest()


def utc_text(ns: int | None) -> str | None:
    return None if ns is None else datetime.fromtimestamp(ns / 1e9, UTC).isoformat(timespec='milliseconds')


def find_sources(run: str | Path, params: str | None = None, db: str | None = None,
                 calibration: str | None = None, register: str | None = None) -> RunSources:
    """The run's bag and files; ValueError with one line for anything missing."""
    bag_dir = Path(run)
    if not bag_dir.is_dir():
        raise ValueError(f'{bag_dir}: not a run folder')
    if not list(bag_dir.glob('*.mcap')):
        raise ValueError(f'{bag_dir}: no bag in this run folder (no .mcap file)')
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', bag.TruncatedBagWarning)   # reported below, in the manifest
        info = bag.bag_info(bag_dir)
    meta = info.metadata.get(bag.RUN_METADATA_NAME, {})
    if params is None:
        recorded = [Path(p) for p in json.loads(meta.get('params_files', '[]'))]
        found = [p for p in recorded if p.is_file()]
        if not found:
            raise ValueError(f'{bag_dir}: the recording names no parameter file that exists '
                             f'({", ".join(map(str, recorded)) or "none"}): give --params')
        params_path = found[0]
    else:
        params_path = Path(params)
    if not params_path.is_file():
        raise ValueError(f'parameter file {params_path} does not exist')
    det = load_node_params(str(params_path), 'detector_node')
    loc = load_node_params(str(params_path), 'localizer_node')

    def pick(given: str | None, from_profile: str, what: str) -> Path | None:
        text = given if given is not None else from_profile
        if not text:
            return None
        path = Path(text).expanduser()
        if not path.is_file():
            raise ValueError(f'{what} {path} does not exist')
        return path
    db_address = db if db is not None else str(det.get('db_path', ''))
    if not db_address:
        raise ValueError(f'no health database: give --db or detector_node.db_path in {params_path}')
    kind, target = parse_db_url(db_address)   # a file, sqlite:///PATH or postgresql://...
    if kind == 'sqlite' and not Path(target).is_file():
        raise ValueError(f'health database {target} does not exist')
    return RunSources(bag_dir, info, dict(meta), params_path, db_address,
                      pick(calibration, str(det.get('calibration_file', '')), 'calibration file'),
                      pick(register, str(loc.get('register_path', '')), 'register'))


def default_out(run: str | Path) -> Path:
    path = Path(run).resolve()
    return path.with_name(path.name + '_bundle')


ARCHIVE_SUFFIXES = ('.tar.gz', '.tgz')


def export_run(src: RunSources, out: Path) -> dict[str, Any]:
    """Write the bundle at `out` (must not exist): a folder, or a gzipped tar of it when `out`
    ends with .tar.gz / .tgz. Returns the manifest."""
    out = Path(out)
    if out.exists() or out.is_symlink():
        raise ValueError(f'{out} exists: not overwritten (choose another --out)')
    archive = out.name.endswith(ARCHIVE_SUFFIXES)
    stem = out.name[:-len(next(s for s in ARCHIVE_SUFFIXES if out.name.endswith(s)))] if archive else out.name
    tmp = out.with_name(f'.{out.name}.partial-{os.getpid()}')
    folder = tmp / stem if archive else tmp
    for leftover in (tmp, Path(f'{tmp}.tar.gz')):
        if leftover.exists():
            shutil.rmtree(leftover) if leftover.is_dir() else leftover.unlink()
    folder.mkdir(parents=True)
    try:
        manifest = _write_bundle(src, folder)
        (folder / 'manifest.json').write_text(json.dumps(manifest, indent=1) + '\n')
        if archive:
            with tarfile.open(f'{tmp}.tar.gz', 'w:gz') as tar:
                tar.add(folder, arcname=stem)
            os.link(f'{tmp}.tar.gz', out)   # fails if `out` appeared meanwhile: never replaced
        else:
            os.rename(tmp, out)   # atomic; a folder that appeared meanwhile is replaced only if empty
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
        Path(f'{tmp}.tar.gz').unlink(missing_ok=True)
    return manifest


def _write_bundle(src: RunSources, tmp: Path) -> dict[str, Any]:
    run_ids, keys, n = _copy_events(src, tmp / 'passages')
    rows = _copy_rows(src.db, tmp / 'health.sqlite', run_ids)
    files = {'parameters': _copy(src.params, tmp / 'parameters.yaml')}
    if src.calibration is not None:
        files['calibration'] = _copy(src.calibration, tmp / 'calibration.yaml')
    if src.register is not None:
        files['register'] = _copy(src.register, tmp / f'register{src.register.suffix}')
    from crossing_detector.report import build_report
    title = f'Run {src.run.get("run_id", "?")} ({src.run.get("coach") or "coach"})'
    with contextlib.chdir(tmp):   # the report names its database and bag relative to the bundle
        html, _ = build_report('health.sqlite', ['passages'], title=title)
    (tmp / 'report.html').write_text(html)
    stamps = sorted(k[3] for k in keys)
    reprocess = ['crossing-batch', 'passages', '--recorded-passages', '--params', 'parameters.yaml']
    if 'calibration' in files:
        reprocess += ['--calibration', 'calibration.yaml']
    size = sum(p.stat().st_size for p in tmp.rglob('*') if p.is_file())
    return {
        'format': BUNDLE_FORMAT, 'version': BUNDLE_VERSION,
        'run_id': src.run.get('run_id', ''), 'coach': src.run.get('coach', ''),
        'start_time_utc': utc_text(src.info.start_ns), 'end_time_utc': utc_text(src.info.end_ns),
        'first_passage_utc': utc_text(stamps[0] if stamps else None),
        'last_passage_utc': utc_text(stamps[-1] if stamps else None),
        'software_version': {'recording': src.run.get('software_version', ''), 'detector': SOFTWARE_VERSION,
                             'exporter': f'aba_status {__version__}'},
        **files,
        'passages': n[topics.PASSAGE.bag_name], 'assessments': n[topics.ASSESSMENT.bag_name],
        'crossing_verdicts': n[topics.CROSSING_HEALTH.bag_name],
        'health_rows': rows,
        'assessment_run_ids': sorted(run_ids),
        'raw_bag': {'path': str(src.bag_dir.resolve()), 'size_bytes': src.info.size_bytes,
                    'messages': src.info.message_count,
                    'truncated_files': [str(p) for p in src.info.truncated_files]},
        'health_db': redact_url(src.db),
        'bundle_size_bytes': size, 'reprocess': ' '.join(reprocess),
        'created_utc': datetime.now(UTC).isoformat(timespec='seconds'),
    }


def _copy(source: Path, target: Path) -> dict[str, Any]:
    shutil.copyfile(source, target)
    return {'file': target.name, 'source': str(source.resolve()), 'sha256': sha256(target),
            'size_bytes': target.stat().st_size}


def _copy_events(src: RunSources, target: Path) -> tuple[set[str], list[tuple], dict[str, int]]:
    """Passages and assessments into a new bag, CDR unchanged; the run ids and keys of the assessments."""
    run_ids, keys = set(), []
    counts = {topics.PASSAGE.bag_name: 0, topics.ASSESSMENT.bag_name: 0, topics.CROSSING_HEALTH.bag_name: 0}
    with bag.BagWriter(target, {**src.run, 'exported_from': str(src.bag_dir.resolve())}) as writer:
        for topic in counts:
            if topic in src.info.topics:
                t = src.info.topics[topic]
                writer.add_topic(topic, t.msgtype, t.qos or None)
        with warnings.catch_warnings():
            warnings.simplefilter('ignore', bag.TruncatedBagWarning)
            for m in bag.read_messages(src.bag_dir, topics=list(counts)):
                writer.write_cdr(m.topic, m.msgtype, m.cdr, m.log_time_ns)
                counts[m.topic] += 1
                if m.topic == topics.ASSESSMENT.bag_name:
                    a = bag.decode(m.msgtype, m.cdr)
                    run_ids.add(a.run_id)
                    keys.append((a.run_id, a.crossing_id, a.channel_name,
                                 stamp_to_ns(a.header.stamp)))
    if not run_ids and src.run.get('run_id'):
        run_ids.add(src.run['run_id'])
    return run_ids, keys, counts


def _copy_rows(db_address: str, target: Path, run_ids: set[str]) -> int:
    """The rows of `run_ids` into a new health database (HealthDB's public API on both sides)."""
    n = 0
    with HealthDB(db_address) as source, HealthDB(target) as out:
        for crossing_id in source.crossing_ids():
            for record in source.history(crossing_id):
                if record.run_id in run_ids:
                    out.append(record)
                    n += 1
    # a file that travels: rollback journal instead of WAL, so reading it (the report, the office)
    # leaves no -wal/-shm files beside it (a read-only WAL connection creates them)
    with contextlib.closing(sqlite3.connect(target)) as conn:
        conn.execute('PRAGMA journal_mode=DELETE')
    return n


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='aba-export', description=__doc__.split('\n\n')[0])
    ap.add_argument('run', help='run folder recorded by aba-record (a rosbag2 folder)')
    ap.add_argument('--out', help='bundle folder to create, or NAME.tar.gz for an archive of it (default: '
                    'RUN_bundle beside RUN); never overwritten')
    ap.add_argument('--params', help='parameter file of the run (default: the one the recorder was started with)')
    ap.add_argument('--db', help='health store: a SQLite file or a postgresql:// URL (default: detector_node.db_path '
                    'of the parameter file)')
    ap.add_argument('--calibration', help='calibration file (default: detector_node.calibration_file)')
    ap.add_argument('--register', help='crossing register (default: localizer_node.register_path)')
    args = ap.parse_args(argv)
    try:
        out = Path(args.out) if args.out else default_out(args.run)
        if out.exists() or out.is_symlink():
            raise ValueError(f'{out} exists: not overwritten (choose another --out)')
        src = find_sources(args.run, args.params, args.db, args.calibration, args.register)
        manifest = export_run(src, out)
    except (OSError, ValueError) as exc:
        print(f'aba-export: error: {exc}', file=sys.stderr)
        return 2
    raw = manifest['raw_bag']['size_bytes']
    size = out.stat().st_size if out.is_file() else manifest['bundle_size_bytes']
    print(f'aba-export: {out}: {manifest["passages"]} passages, {manifest["assessments"]} assessments, '
          f'{manifest["health_rows"]} health rows; {size / 1e6:.2f} MB '
          f'({100 * size / max(raw, 1):.2f} % of the raw bag, {raw / 1e6:.1f} MB)')
    return 0


if __name__ == '__main__':
    sys.exit(main())
