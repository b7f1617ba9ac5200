"""Disk retention of the recorder's raw bags (ROS-free; issue 17).

Raw bags grow by about 2.7 GB per hour of 8 channels. The runs that `aba-record` wrote next to
the current one (bag directories in the same folder whose metadata.yaml names `recorder:
aba-record`) are kept to at most `max_bytes` in total and `max_age_s` since their last write:
the oldest finished run goes first. With `min_free_bytes`, the oldest finished runs also go while
the file system has less free space than that (other files filling the disk), so the recorder's
free-space guard does not stop a run while old raw data could still make room.
A run's raw data is deleted, its passages and assessments
(`crossings/passage`, `crossings/assessment`: each passage carries its own ABA window) are kept:
the run's directory is rewritten as a bag of just those topics, with the original `aba_run`
metadata plus a `retention` record (when, how many bytes went). Never touched: the run being
recorded, runs without metadata.yaml (killed recordings: not known to be finished; `aba_bag
repair` them first), anything that is not an aba-record bag, and runs already pruned.
"""
from __future__ import annotations

import json
import shutil
import time
from dataclasses import dataclass, field
from datetime import datetime, UTC
from pathlib import Path
from typing import Callable

from . import bag, topics

KEEP_TOPICS = (topics.PASSAGE.bag_name, topics.ASSESSMENT.bag_name)
WORK_DIR = '.aba_retention'          # inside the runs' folder: rewrites in progress


@dataclass
class RunDir:
    path: Path
    size_bytes: int
    last_write_s: float               # newest file's mtime [s since the epoch]
    finished: bool                    # has metadata.yaml (closed by the recorder)
    pruned: bool                      # raw data already deleted by retention
    custom_data: dict = field(default_factory=dict)


@dataclass
class Deletion:
    run: str
    freed_bytes: int
    reason: str                       # 'quota' | 'age' | 'free_space'
    kept_messages: int


def _dir_size(path: Path) -> tuple[int, float]:
    size, newest = 0, 0.0
    for f in path.rglob('*'):
        if f.is_file():
            st = f.stat()
            size += st.st_size
            newest = max(newest, st.st_mtime)
    return size, newest or path.stat().st_mtime


def _custom_data(path: Path) -> dict | None:
    """metadata.yaml's custom_data of an aba-record bag directory; None for anything else."""
    try:
        return dict(bag.read_metadata_yaml(path / 'metadata.yaml').get('custom_data') or {})
    except (OSError, ValueError, TypeError):
        return None


class Retention:
    """Keeps the runs' folder `root` within `max_bytes` / `max_age_s` (None: no limit)."""

    def __init__(self, root: Path, current: Path, max_bytes: int | None = None, max_age_s: float | None = None,
                 min_free_bytes: int | None = None,
                 log: Callable[[str], None] = print, now: Callable[[], float] = time.time) -> None:
        for name, value in (('quota', max_bytes), ('age', max_age_s), ('free-space target', min_free_bytes)):
            if value is not None and value < 0:
                raise ValueError(f'retention {name} must be >= 0, got {value}')
        self.root, self.current = Path(root).resolve(), Path(current).resolve()
        self.max_bytes, self.max_age_s, self.min_free_bytes = max_bytes, max_age_s, min_free_bytes
        self.log, self.now = log, now
        self.deletions: list[Deletion] = []
        self.total_bytes = 0              # of all aba-record runs in root, the current one included
        self.over_quota = False           # still above the quota with nothing left to delete
        self.free_bytes = -1              # free space of root's file system after the last enforce
        self.unfinished: list[RunDir] = []  # bag folders without metadata.yaml (killed recordings): kept
        self.error = ''

    @property
    def enabled(self) -> bool:
        return self.max_bytes is not None or self.max_age_s is not None or self.min_free_bytes is not None

    def _short_of_space(self) -> bool:
        return self.min_free_bytes is not None and bag.free_disk_bytes(self.root) < self.min_free_bytes

    def runs(self) -> list[RunDir]:
        """The aba-record runs in root (the current one included), oldest last write first."""
        found = []
        for path in self.root.iterdir() if self.root.is_dir() else ():
            if not path.is_dir() or path.name.startswith('.'):
                continue
            data = _custom_data(path)
            is_current = path.resolve() == self.current
            if data is None and not is_current and not any(path.glob('*.mcap')):
                continue   # not a bag (a killed recording has .mcap files but no metadata.yaml)
            if data is not None and data.get('recorder') != 'aba-record' and not is_current:
                continue
            size, newest = _dir_size(path)
            found.append(RunDir(path, size, newest, finished=data is not None and not is_current,
                                pruned=bool(data and 'retention' in data), custom_data=data or {}))
        return sorted(found, key=lambda r: r.last_write_s)

    def enforce(self) -> list[Deletion]:
        """Delete the raw data of the runs over age, then of the oldest until within the quota and
        the free-space target."""
        done: list[Deletion] = []
        try:
            self._clean_work_dir()
            runs = self.runs()
            candidates = [r for r in runs if r.finished and not r.pruned]
            if self.max_age_s is not None:
                for run in [r for r in candidates if self.now() - r.last_write_s > self.max_age_s]:
                    done.append(self._prune(run, 'age'))
                    candidates.remove(run)
            runs = self.runs()
            self.unfinished = [r for r in runs if not r.finished and r.path.resolve() != self.current]
            self.total_bytes = sum(r.size_bytes for r in runs)
            while self.max_bytes is not None and self.total_bytes > self.max_bytes and candidates:
                run = candidates.pop(0)
                done.append(self._prune(run, 'quota'))
                self.total_bytes -= done[-1].freed_bytes
            while self._short_of_space() and candidates:
                done.append(self._prune(candidates.pop(0), 'free_space'))
                self.total_bytes -= done[-1].freed_bytes
            self.over_quota = self.max_bytes is not None and self.total_bytes > self.max_bytes
            self.free_bytes = bag.free_disk_bytes(self.root)
            self.error = ''
        except OSError as exc:
            self.error = f'retention failed: {exc}'
            self.log(self.error)
        self.deletions += done
        return done

    def _clean_work_dir(self) -> None:
        """Finish or undo a rewrite that was interrupted (power cut, SIGKILL), then clear the work
        folder: a run moved aside (`<run>.deleting`) goes back unless its kept bag was complete."""
        work = self.root / WORK_DIR
        if not work.exists():
            return
        for doomed in work.glob('*.deleting'):
            target = self.root / doomed.name[:-len('.deleting')]
            kept = work / target.name
            if not target.exists():
                (kept if (kept / 'metadata.yaml').exists() else doomed).rename(target)
        shutil.rmtree(work)

    def _prune(self, run: RunDir, reason: str) -> Deletion:
        work = self.root / WORK_DIR
        work.mkdir(exist_ok=True)
        kept_path = work / run.path.name
        meta = dict(run.custom_data)
        meta['retention'] = json.dumps({'raw_deleted_utc': datetime.now(UTC).isoformat(timespec='seconds'),
                                        'raw_bytes': run.size_bytes, 'reason': reason,
                                        'kept_topics': list(KEEP_TOPICS)})
        count = 0
        with bag.BagWriter(kept_path, meta) as writer:
            for m in bag.read_messages(run.path, topics=KEEP_TOPICS):
                writer.write_cdr(m.topic, m.msgtype, m.cdr, m.log_time_ns)
                count += 1
        doomed = work / (run.path.name + '.deleting')
        run.path.rename(doomed)
        kept_path.rename(run.path)
        shutil.rmtree(doomed)
        shutil.rmtree(work)
        freed = run.size_bytes - _dir_size(run.path)[0]
        ended = datetime.fromtimestamp(run.last_write_s, UTC).isoformat(timespec='seconds')
        self.log(f'retention ({reason}): deleted the raw data of run {run.path.name} '
                 f'({freed / 1e6:.1f} MB, last written {ended}); kept its {count} passages and assessments')
        return Deletion(run.path.name, freed, reason, count)

    def status(self) -> tuple[int, str, dict]:
        """(level, message, values) for /diagnostics: 0 OK, 1 WARN over quota or short of space, 2 ERROR failed."""
        freed = sum(d.freed_bytes for d in self.deletions)
        values = {'deleted_runs': len(self.deletions), 'deleted_gb': freed / 1e9, 'runs_gb': self.total_bytes / 1e9,
                  'max_gb': '' if self.max_bytes is None else self.max_bytes / 1e9,
                  'max_days': '' if self.max_age_s is None else self.max_age_s / 86400,
                  'min_free_gb': '' if self.min_free_bytes is None else self.min_free_bytes / 1e9,
                  'free_gb': self.free_bytes / 1e9,
                  'last_deleted': self.deletions[-1].run if self.deletions else '',
                  'unfinished_runs': ' '.join(r.path.name for r in self.unfinished),
                  'unfinished_gb': sum(r.size_bytes for r in self.unfinished) / 1e9}
        if self.error:
            return 2, self.error, values
        if self.over_quota:
            unfinished = (f'; {len(self.unfinished)} killed recordings without metadata.yaml are kept '
                          f'(repair them: python -m aba_acquisition.bag repair)') if self.unfinished else ''
            assert self.max_bytes is not None   # over_quota implies a quota
            return 1, (f'runs take {self.total_bytes / 1e9:.3g} GB > quota {self.max_bytes / 1e9:.3g} GB and only '
                       f'the current run is left to delete{unfinished}'), values
        if self.min_free_bytes is not None and 0 <= self.free_bytes < self.min_free_bytes:
            return 1, (f'free disk {self.free_bytes / 1e9:.3g} GB < target {self.min_free_bytes / 1e9:.3g} GB and '
                       f'no finished run\'s raw data is left to delete'), values
        return 0, f'{len(self.deletions)} runs\' raw data deleted ({freed / 1e9:.3g} GB)', values
