"""Run metadata (the ``aba_run`` record) and rosbag2 v9 metadata.yaml, written and read."""
from __future__ import annotations

import json
import socket
from dataclasses import dataclass
from datetime import datetime, UTC
from pathlib import Path
from typing import Any, Mapping, Sequence

import yaml

from .types import ROSBAG2_VERSION, type_hash


def software_version() -> str:
    """Version of the installed aba_acquisition package, with the git commit when available."""
    from importlib.metadata import PackageNotFoundError, version
    try:
        text = version('aba_acquisition')
    except PackageNotFoundError:
        text = 'unknown'
    head = Path(__file__).resolve().parents[4] / '.git' / 'HEAD'
    try:
        ref = head.read_text().strip()
        if ref.startswith('ref: '):
            ref = (head.parent / ref[5:]).read_text().strip()
        text += f'+g{ref[:10]}'
    except OSError:
        pass
    return text


def run_metadata(coach: str = '', run_id: str = '', parameters: Mapping[str, Any] | None = None,
                 **extra: Any) -> dict[str, str]:
    """The `aba_run` metadata record: who, when, which software, with which parameters."""
    now = datetime.now(UTC)
    data = {'coach': coach, 'run_id': run_id or now.strftime('run_%Y%m%dT%H%M%SZ'),
            'date': now.isoformat(timespec='seconds'), 'software_version': software_version(),
            'host': socket.gethostname(), 'parameters': json.dumps(dict(parameters or {}), sort_keys=True)}
    data.update({k: v if isinstance(v, str) else json.dumps(v) for k, v in extra.items()})
    return data


@dataclass
class TopicStats:
    msgtype: str
    qos: list
    count: int = 0


@dataclass
class FileStats:
    path: Path
    start_ns: int | None = None
    end_ns: int = 0
    count: int = 0


def write_metadata_yaml(bag_dir: Path, files: Sequence[FileStats], topics: Mapping[str, TopicStats],
                        compression: str, custom_data: Mapping[str, str]) -> Path:
    """rosbag2 v9 metadata.yaml (what rosbags' Reader and `ros2 bag` expect in a bag directory)."""
    starts = [f.start_ns for f in files if f.start_ns is not None]
    start = min(starts) if starts else 0
    end = max((f.end_ns for f in files if f.count), default=start)
    info = {
        'version': ROSBAG2_VERSION,
        'storage_identifier': 'mcap',
        'relative_file_paths': [f.path.name for f in files],
        'duration': {'nanoseconds': end - start},
        'starting_time': {'nanoseconds_since_epoch': start},
        'message_count': sum(f.count for f in files),
        'topics_with_message_count': [
            {'topic_metadata': {'name': t, 'type': s.msgtype, 'serialization_format': 'cdr',
                                'offered_qos_profiles': s.qos, 'type_description_hash': type_hash(s.msgtype)},
             'message_count': s.count} for t, s in topics.items()],
        'compression_format': '',   # MCAP chunk compression is inside the files (storage level)
        'compression_mode': '',
        'files': [{'path': f.path.name,
                   'starting_time': {'nanoseconds_since_epoch': f.start_ns or 0},
                   'duration': {'nanoseconds': (f.end_ns - f.start_ns)
                                if f.count and f.start_ns is not None else 0},
                   'message_count': f.count} for f in files],
        'custom_data': dict(custom_data) or None,
        'ros_distro': 'jazzy',
    }
    target = bag_dir / 'metadata.yaml'
    tmp = target.with_suffix('.yaml.tmp')
    tmp.write_text(yaml.safe_dump({'rosbag2_bagfile_information': info}, sort_keys=False))
    tmp.replace(target)
    return target



_SAFE_LOADER = getattr(yaml, 'CSafeLoader', yaml.SafeLoader)   # libyaml's: ~10 ms less per bag read


def read_metadata_yaml(path: Path) -> dict[str, Any]:
    """The ``rosbag2_bagfile_information`` map of a bag directory's metadata.yaml; ValueError (one
    line) when the file is not YAML, not rosbag2 metadata, or lists no file names."""
    try:
        data = yaml.load(path.read_bytes(), Loader=_SAFE_LOADER)
    except yaml.YAMLError as exc:
        mark = getattr(exc, 'problem_mark', None)
        where = f' (line {mark.line + 1})' if mark is not None else ''
        raise ValueError(f'{path}: not valid YAML{where}') from None
    info = data.get('rosbag2_bagfile_information') if isinstance(data, dict) else None
    files = info.get('relative_file_paths') if isinstance(info, dict) else None
    if not isinstance(files, list) or not all(isinstance(f, str) for f in files):
        raise ValueError(f'{path}: not rosbag2 metadata (no rosbag2_bagfile_information.relative_file_paths list)')
    assert isinstance(info, dict)   # files is a list only when info is a dict
    return info
