"""The fleet archive (ROS-free core of `crossing-fleet`): every run of an archive through the
batch path (`batch.iter_bag_passages` + `evaluation.evaluate`, as `crossing-batch`), one task
per run, results in a health store (`health_db.HealthDB`, SQLite or PostgreSQL).

A run is one bag (a rosbag2 directory or a ``.mcap`` file); an archive is a folder of them, in
any depth (e.g. one folder per coach). A run is identified by the ``run_id`` of its ``aba_run``
metadata (else the bag's name) and processed with a `RunKey`: software version, sha256 of the
calibration and register files and of the localizer/detector settings. A run already in the
store with the same key is skipped. A run's wheel assessments, its crossing verdicts (every
wheel of a crossing pass combined, `crossing_verdict.verdicts_of`, as `crossing-batch --db`),
the states over runs of the crossings it passed and its `runs` row are written in one
transaction: stored whole or not at all.
`process_run` never raises: a failure (a bag that cannot be read, a register that does not match
the run) is its one-line result, so the other runs go on; a damaged bag is processed up to what
its reader could recover and the result says what was lost (`aba_acquisition.bag.FileDamage`).
"""
from __future__ import annotations

import dataclasses
import glob
import hashlib
import json
import math
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Iterable, Sequence

from . import SOFTWARE_VERSION
from .cli_batch import BatchSettings
from .health_db import HealthDB, HealthRecord, RunKey, health_record
from .register import Register

if TYPE_CHECKING:
    from aba_acquisition.bag import FileDamage

    from .crossing_verdict import CrossingVerdict

#: a run with no passage whose GPS track stays this far from every register crossing was
#: recorded somewhere the register does not cover
REGISTER_MISMATCH_M = 2_000.0


@dataclass(frozen=True)
class FleetJob:
    """What every task gets: the settings (loaded and checked once by the client), the loaded
    register, the store address and the key parts that do not depend on the run."""
    settings: BatchSettings
    register: Register
    db_url: str
    software_version: str
    calibration_hash: str
    register_hash: str
    settings_hash: str

    def key(self, run_id: str) -> RunKey:
        return RunKey(run_id, self.software_version, self.calibration_hash, self.register_hash,
                      self.settings_hash)


@dataclass(frozen=True)
class RunResult:
    bag: str
    run_id: str
    status: str                    # done | skipped | failed
    passages: int = 0
    assessed: int = 0
    crossings: int = 0             # crossing verdicts (crossing passes)
    degraded: int = 0              # of them with a type 1 or type 2 verdict
    recording_s: float = 0.0       # recorded time span of the bag
    cpu_s: float = 0.0             # process time of the task
    wall_s: float = 0.0
    error: str = ''                # why it failed; for a skipped run, a bag of the same run id
    damage: str = ''               # what a damaged bag lost (its intact part was processed); '' intact


def file_sha256(path: str | Path | None) -> str:
    """sha256 of a file's bytes ('' for no file)."""
    if not path:
        return ''
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def settings_sha256(settings: BatchSettings) -> str:
    """sha256 of the localizer and detector settings (the run id excluded)."""
    loc = {k: v for k, v in settings.loc_config.as_mapping().items() if k != 'run_id'}
    det = dataclasses.asdict(settings.det_config)
    text = json.dumps({'localizer': loc, 'detector': det, 'error_severity': settings.error_severity},
                      sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


def make_job(settings: BatchSettings, register: Register, db_url: str,
             software_version: str = SOFTWARE_VERSION) -> FleetJob:
    return FleetJob(settings, register, db_url, software_version, file_sha256(settings.calibration_path),
                    file_sha256(settings.register_path), settings_sha256(settings))


def _is_bag_dir(path: Path) -> bool:
    """A rosbag2 directory: metadata.yaml, or (a killed recording) splits named <dir>_<i>.mcap;
    other .mcap files in a folder are single-file runs."""
    return (path / 'metadata.yaml').exists() or any(path.glob(f'{glob.escape(path.name)}_*.mcap'))


def discover_runs(archives: Sequence[str | Path]) -> list[Path]:
    """Every bag under the archive folders (or bags given directly), sorted, each once."""
    out: list[Path] = []
    for archive in archives:
        root = Path(archive)
        if not root.exists():
            raise FileNotFoundError(f'archive {root} does not exist')
        if root.is_file() or _is_bag_dir(root):
            out.append(root)
            continue
        found: list[Path] = []
        for path in sorted(root.rglob('*')):
            if any(path.is_relative_to(f) for f in found):
                continue
            if (path.is_dir() and _is_bag_dir(path)) or (path.suffix == '.mcap' and not _is_bag_dir(path.parent)):
                found.append(path)
        if not found:
            raise FileNotFoundError(f'archive {root} holds no bag (rosbag2 directory or .mcap file)')
        out += found
    seen: set[Path] = set()
    unique = []
    for p in out:
        resolved = p.resolve()
        if resolved not in seen:
            seen.add(resolved)
            unique.append(p)
    return unique


def run_identity(bag: Path) -> tuple[str, float]:
    """(run id, recorded span [s]) of a bag from its summary and `aba_run` metadata."""
    from aba_acquisition.bag import RUN_METADATA_NAME, bag_info
    info = bag_info(bag)
    run_id = info.metadata.get(RUN_METADATA_NAME, {}).get('run_id', '') or (bag.stem if bag.is_file() else bag.name)
    return run_id, info.duration_s


def localize_and_assess(bag: Path, job: FleetJob, run_id: str, damage: list[FileDamage] | None = None
                        ) -> tuple[list[HealthRecord], list[CrossingVerdict]]:
    """The wheel records and crossing verdicts of one run, as `crossing-batch` makes them; what the
    reader skipped in a damaged bag is appended to `damage`."""
    from .batch import iter_bag_passages
    from .crossing_verdict import CrossingCollector
    from .evaluation import evaluate
    st = job.settings
    loc_config = dataclasses.replace(st.loc_config, run_id=run_id)
    collector = CrossingCollector(st.calibration, st.det_config, st.error_severity, st.wheels)
    records, verdicts = [], []
    for passage in iter_bag_passages(bag, job.register, loc_config, damage=damage):
        ev = evaluate(passage, st.calibration, st.det_config, st.error_severity)
        records.append(health_record(passage, ev, st.det_config, job.software_version))
        verdicts += collector.add(passage, ev)
    return records, verdicts + collector.flush()


def store_run(db: HealthDB, job: FleetJob, key: RunKey, records: Sequence[HealthRecord],
              verdicts: Sequence[CrossingVerdict], bag: str, processed_s: float, damage: str = '') -> None:
    """A processed run into the store in one transaction: its wheel records, `runs` row, crossing
    verdicts and the states of the crossings it passed (`crossing_db.CrossingStore`)."""
    from .crossing_db import CrossingStore
    with db.transaction():
        db.append_run(key, records, bag=bag, processed_s=processed_s, crossings=len(verdicts), damage=damage)
        CrossingStore(db, job.settings.det_config, software_version=job.software_version).append_verdicts(verdicts)


def nearest_crossing_m(bag: Path, register: Register) -> float:
    """Closest approach [m] of the bag's GPS fixes to any register crossing (inf without a valid
    fix). Reads the fix messages with the bag's own decoder, independent of the batch path."""
    import numpy as np
    from aba_acquisition.bag import decode, normalize_topic, read_messages
    from scipy.spatial import cKDTree

    from .geodesy import LocalPlane
    from .localizer_input import TOPICS
    from .localizer_records import NAVSAT_NO_FIX
    lat, lon = [], []
    for m in read_messages(bag, topics=[normalize_topic(TOPICS['fix'][0])]):
        fix = decode(m.msgtype, m.cdr)
        if fix.status.status > NAVSAT_NO_FIX and math.isfinite(fix.latitude) and math.isfinite(fix.longitude):
            lat.append(float(fix.latitude))
            lon.append(float(fix.longitude))
    if not lat:
        return math.inf
    plane = LocalPlane(float(np.mean(lat)), float(np.mean(lon)))
    e, n = plane.to_en(np.array(lat), np.array(lon))
    ce, cn = plane.to_en(np.array([c.lat_deg for c in register.crossings]),
                         np.array([c.lon_deg for c in register.crossings]))
    distance_m, _ = cKDTree(np.column_stack([ce, cn])).query(np.column_stack([e, n]))   # fixes x crossings
    return float(np.min(distance_m))


def register_mismatch(bag: Path, register: Register) -> str:
    """Why a run without any passage does not match the register ('' if its GPS track comes within
    `REGISTER_MISMATCH_M` of a register crossing: it simply passed none)."""
    distance = nearest_crossing_m(bag, register)
    if not math.isfinite(distance):
        return 'no passage and no valid GPS fix in the run: cannot tell where it was recorded'
    if distance > REGISTER_MISMATCH_M:
        return (f'register does not match the run: its GPS track stays {distance / 1000:.1f} km from every '
                f'crossing of the register')
    return ''


def process_run(bag: str | Path, job: FleetJob) -> RunResult:
    """One run end to end (the Dask task): identify, skip if done, localize, assess, store."""
    import warnings
    t0, c0 = time.perf_counter(), time.process_time()
    bag = Path(bag)
    run_id, span = '', 0.0
    damage: list[FileDamage] = []

    def result(status: str, records: Sequence[HealthRecord] = (), verdicts: Sequence[CrossingVerdict] = (),
               error: str = '') -> RunResult:
        return RunResult(str(bag), run_id, status, len(records), sum(bool(r.assessed) for r in records),
                         len(verdicts), sum(v.verdict not in ('nominal', 'not_assessed') for v in verdicts),
                         span, time.process_time() - c0, time.perf_counter() - t0, error, damage_text(damage))

    try:
        with warnings.catch_warnings():
            warnings.simplefilter('ignore')    # a damaged bag's losses are in `damage`, reported once
            run_id, span = run_identity(bag)
            with HealthDB(job.db_url) as db:
                key = job.key(run_id)
                done_from = db.processed_bag(key)
                if done_from is not None:
                    same = Path(done_from).resolve() == bag.resolve()
                    return result('skipped', error='' if same else f'run id {run_id!r} was processed from '
                                  f'another bag, {done_from}: rename one of them')
                records, verdicts = localize_and_assess(bag, job, run_id, damage)
                if not records:
                    mismatch = register_mismatch(bag, job.register)
                    if mismatch:
                        return result('failed', error=mismatch)
                store_run(db, job, key, records, verdicts, str(bag), time.perf_counter() - t0, damage_text(damage))
        return result('done', records, verdicts)
    except Exception as exc:   # noqa: BLE001 -- a task reports, the archive goes on
        where = traceback.extract_tb(exc.__traceback__)[-1]
        text = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        return result('failed', error=f'{type(exc).__name__}: {text} ({Path(where.filename).name}:{where.lineno})')


def damage_text(damage: Sequence[FileDamage]) -> str:
    """One line: what the reader skipped in each damaged file of a bag ('' for an intact bag)."""
    return '; '.join(d.describe() for d in damage)


def warm_up() -> None:
    """Import what a task needs (scipy, the CWT, rosbags types), e.g. on every worker at start."""
    from aba_acquisition.bag import typestore
    from . import batch, evaluation  # noqa: F401
    typestore()


def summarize(results: Iterable[RunResult]) -> dict[str, float]:
    """Totals of a fleet job: runs per status (and done from a damaged bag), passages, crossing
    verdicts, recorded and CPU seconds."""
    rs = list(results)
    done = [r for r in rs if r.status == 'done']
    return {'runs': len(rs), 'done': len(done), 'skipped': sum(r.status == 'skipped' for r in rs),
            'failed': sum(r.status == 'failed' for r in rs), 'damaged': sum(bool(r.damage) for r in done),
            'passages': sum(r.passages for r in done), 'crossings': sum(r.crossings for r in done),
            'degraded': sum(r.degraded for r in done),
            'recording_s': sum(r.recording_s for r in done), 'cpu_s': sum(r.cpu_s for r in done)}
