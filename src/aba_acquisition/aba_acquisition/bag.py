"""ROS 2 MCAP bags written and read without rclpy (docs/design.md "Recording and replay").

File layout (a rosbag2 directory, what `ros2 bag record -s mcap` produces)::

    <bag>/                      the bag; its name names the run
      <bag>_0.mcap              one self-contained MCAP file per split (Foxglove opens each)
      <bag>_1.mcap ...
      metadata.yaml             rosbag2 v9 metadata, written when the recording is closed

A single ``.mcap`` file (no split, no metadata.yaml) is written when the path ends in ``.mcap``.
Every MCAP file has profile ``ros2``, one ``ros2msg`` schema per type holding the full message
definition with its dependencies, ``cdr`` channels carrying ``offered_qos_profiles`` and
``topic_type_hash`` like rosbag2, zstd- or lz4-compressed chunks, and a metadata record
``aba_run`` naming the run (coach, run id, date, software version, parameters).

Crash safety: a chunk is written to the file with one unbuffered write as soon as it is full or
older than ``flush_interval_s``, so a process killed with SIGKILL loses at most the chunk in
progress. `read_messages` reads such a file (no summary, no footer, a record cut anywhere) up to
its last complete chunk and warns with `TruncatedBagWarning`; `repair` rewrites it into a
complete file and metadata.yaml so other tools (rosbags, ros2 bag) open it as well.

Message types: the rosbags Jazzy typestore plus the suite's own ``aba_msgs`` types, registered
from the installed ``.msg`` files (ament index) or from the source tree.
"""
from __future__ import annotations

import io
import json
import os
import re
import socket
import struct
import time
import warnings
from dataclasses import dataclass, field
from datetime import datetime, timezone
from functools import lru_cache
from pathlib import Path
from typing import Any, Iterable, Iterator, Mapping, NamedTuple, Sequence, Union

import yaml
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Message, Metadata, Schema
from mcap.stream_reader import breakup_chunk
from mcap.writer import CompressionType, Writer

PathLike = Union[str, os.PathLike]
BagSource = Union[PathLike, Sequence[PathLike]]

MCAP_MAGIC = b'\x89MCAP0\r\n'
RUN_METADATA_NAME = 'aba_run'
ROSBAG2_VERSION = 9

#: the suite's topics and their types (docs/design.md, "Data flow and topics")
SUITE_TOPICS: dict[str, str] = {
    '/aba/raw': 'aba_msgs/msg/AbaBlock',
    '/gps/fix': 'sensor_msgs/msg/NavSatFix',
    '/gps/vel': 'geometry_msgs/msg/TwistStamped',
    '/gps/time_reference': 'sensor_msgs/msg/TimeReference',
    '/tacho': 'aba_msgs/msg/Tacho',
    '/crossings/passage': 'aba_msgs/msg/CrossingPassage',
    '/crossings/assessment': 'aba_msgs/msg/CrossingAssessment',
    '/crossings/health': 'aba_msgs/msg/CrossingHealth',
    '/diagnostics': 'diagnostic_msgs/msg/DiagnosticArray',
}

COMPRESSIONS = {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4, 'none': CompressionType.NONE}


class TruncatedBagWarning(UserWarning):
    """A bag file ends before its footer: read up to the last complete chunk."""


class BagMessage(NamedTuple):
    topic: str          # fully qualified, e.g. "/aba/raw"
    msgtype: str        # e.g. "aba_msgs/msg/AbaBlock"
    log_time_ns: int    # reception time at the recorder [ns since epoch]
    cdr: bytes          # the serialized message as published


# ----------------------------------------------------------------------------- names and types

def normalize_topic(topic: str) -> str:
    """'aba/raw' -> '/aba/raw' (the recorder stores fully qualified names, like rosbag2)."""
    return topic if topic.startswith('/') else '/' + topic


def normalize_msgtype(msgtype: str) -> str:
    """'aba_msgs/AbaBlock' -> 'aba_msgs/msg/AbaBlock'."""
    parts = msgtype.split('/')
    if len(parts) == 2:
        return f'{parts[0]}/msg/{parts[1]}'
    if len(parts) == 3 and parts[1] == 'msg':
        return msgtype
    raise ValueError(f'not a ROS 2 message type name: {msgtype!r}')


def aba_msgs_dir() -> Path:
    """Where the aba_msgs `.msg` files are: the installed share dir, else the source tree."""
    try:
        from ament_index_python.packages import get_package_share_directory
        installed = Path(get_package_share_directory('aba_msgs')) / 'msg'
        if installed.is_dir():
            return installed
    except Exception:  # no ament index (plain Python): fall back to the source tree
        pass
    source = Path(__file__).resolve().parents[2] / 'aba_msgs' / 'msg'
    if source.is_dir():
        return source
    raise FileNotFoundError('aba_msgs .msg files not found (neither installed nor in the source tree)')


@lru_cache(maxsize=1)
def typestore():
    """The rosbags Jazzy typestore with the aba_msgs types registered (cached)."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    types: dict = {}
    for msg_file in sorted(aba_msgs_dir().glob('*.msg')):
        types.update(get_types_from_msg(msg_file.read_text(), f'aba_msgs/msg/{msg_file.stem}'))
    store.register(types)
    return store


def message_definition(msgtype: str) -> str:
    """Full ros2msg text of `msgtype` with every dependency appended (rosbag2's schema format)."""
    text, _ = typestore().generate_msgdef(normalize_msgtype(msgtype), ros_version=2)
    return text


def type_hash(msgtype: str) -> str:
    """RIHS01 type hash (rosbag2's `topic_type_hash`)."""
    return typestore().hash_rihs01(normalize_msgtype(msgtype))


def decode(msgtype: str, cdr: bytes) -> Any:
    """CDR bytes -> rosbags message object (numeric arrays as numpy arrays)."""
    return typestore().deserialize_cdr(cdr, normalize_msgtype(msgtype))


def encode(msgtype: str, msg: Any) -> bytes:
    """An rclpy message (serialized by rclpy) or a rosbags message object -> CDR bytes."""
    if hasattr(type(msg), 'get_fields_and_field_types') and hasattr(type(msg), '_TYPE_SUPPORT'):
        from rclpy.serialization import serialize_message
        return serialize_message(msg)
    return bytes(typestore().serialize_cdr(msg, normalize_msgtype(msgtype)))


def message_class(msgtype: str):
    """The rosbags dataclass of `msgtype`, for building messages from plain data."""
    return typestore().types[normalize_msgtype(msgtype)]


def qos_profile_dict(reliability: str = 'reliable', depth: int = 10, history: str = 'keep_last',
                     durability: str = 'volatile') -> dict:
    """One offered QoS profile as rosbag2 v9 writes it in metadata.yaml and MCAP channels."""
    infinite = {'sec': 2147483647, 'nsec': 4294967295}
    return {'history': history, 'depth': int(depth), 'reliability': reliability, 'durability': durability,
            'deadline': dict(infinite), 'lifespan': dict(infinite), 'liveliness': 'automatic',
            'liveliness_lease_duration': dict(infinite), 'avoid_ros_namespace_conventions': False}


def software_version() -> str:
    """Version of the installed aba_acquisition package, with the git commit when available."""
    from importlib.metadata import PackageNotFoundError, version
    try:
        text = version('aba_acquisition')
    except PackageNotFoundError:
        text = 'unknown'
    head = Path(__file__).resolve().parents[3] / '.git' / 'HEAD'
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
    now = datetime.now(timezone.utc)
    data = {'coach': coach, 'run_id': run_id or now.strftime('run_%Y%m%dT%H%M%SZ'),
            'date': now.isoformat(timespec='seconds'), 'software_version': software_version(),
            'host': socket.gethostname(), 'parameters': json.dumps(dict(parameters or {}), sort_keys=True)}
    data.update({k: v if isinstance(v, str) else json.dumps(v) for k, v in extra.items()})
    return data


# ----------------------------------------------------------------------------- writing

class _UnbufferedFile:
    """Write-through file for mcap.Writer: every record reaches the OS at once (SIGKILL-safe)."""

    def __init__(self, path: Path) -> None:
        self._file = open(path, 'wb', buffering=0)
        self._pos = 0

    def write(self, data) -> int:
        view = memoryview(data).cast('B')
        total = len(view)
        while view:
            view = view[self._file.write(view):]
        self._pos += total
        return total

    def tell(self) -> int:
        return self._pos

    def flush(self) -> None:
        pass

    def close(self) -> None:
        self._file.close()


@dataclass
class _TopicStats:
    msgtype: str
    qos: list
    count: int = 0


@dataclass
class _FileStats:
    path: Path
    start_ns: int | None = None
    end_ns: int = 0
    count: int = 0


class BagWriter:
    """Writes a ROS 2 MCAP bag (see the module docstring for the layout); a context manager.

    `path` ending in ``.mcap`` -> one file; otherwise a rosbag2 directory, split into a new
    ``<bag>_<i>.mcap`` when the current file exceeds `split_size_bytes` or spans more than
    `split_duration_s` of log time. `metadata` (str -> str, e.g. from `run_metadata`) goes into
    every file's ``aba_run`` record and into metadata.yaml's custom_data. `qos` maps a topic to
    its offered QoS profile dicts (`qos_profile_dict`); unknown topics get reliable, depth 10.
    """

    def __init__(self, path: PathLike, metadata: Mapping[str, Any] | None = None, compression: str = 'zstd',
                 chunk_size: int = 1 << 20, split_size_bytes: int | None = None,
                 split_duration_s: float | None = None, flush_interval_s: float = 2.0,
                 qos: Mapping[str, Sequence[Mapping]] | None = None) -> None:
        if compression not in COMPRESSIONS:
            raise ValueError(f'compression must be one of {sorted(COMPRESSIONS)}, got {compression!r}')
        if chunk_size <= 0 or flush_interval_s <= 0:
            raise ValueError('chunk_size and flush_interval_s must be > 0')
        if split_size_bytes is not None and split_size_bytes <= 0:
            raise ValueError('split_size_bytes must be > 0')
        if split_duration_s is not None and split_duration_s <= 0:
            raise ValueError('split_duration_s must be > 0')
        self.path = Path(path)
        self.single_file = self.path.suffix == '.mcap'
        if self.single_file and (split_size_bytes or split_duration_s):
            raise ValueError('a single .mcap file cannot be split: give a directory path to split')
        if self.path.exists() and (self.single_file or any(self.path.iterdir())):
            raise FileExistsError(f'bag {self.path} exists already; choose a new name')
        self.metadata = {str(k): v if isinstance(v, str) else json.dumps(v) for k, v in (metadata or {}).items()}
        self.compression = compression
        self.chunk_size = int(chunk_size)
        self.split_size_bytes = split_size_bytes
        self.split_duration_ns = None if split_duration_s is None else int(split_duration_s * 1e9)
        self.flush_interval_s = flush_interval_s
        self._qos = {normalize_topic(t): [dict(p) for p in v] for t, v in (qos or {}).items()}
        self._topics: dict[str, _TopicStats] = {}
        self._files: list[_FileStats] = []
        self._writer: Writer | None = None
        self._stream: _UnbufferedFile | None = None
        self._channels: dict[str, int] = {}
        self._schemas: dict[str, int] = {}
        self._chunk_opened = 0.0
        self._closed_bytes = 0
        self._closed = False
        if not self.single_file:
            self.path.mkdir(parents=True, exist_ok=True)
        self._open_file()

    # -- public API
    def add_topic(self, topic: str, msgtype: str, qos: Sequence[Mapping] | None = None) -> None:
        """Declare a topic before its first message (optional; `write*` declares on first use)."""
        topic, msgtype = normalize_topic(topic), normalize_msgtype(msgtype)
        known = self._topics.get(topic)
        if known is not None:
            if known.msgtype != msgtype:
                raise ValueError(f'topic {topic} already has type {known.msgtype}, not {msgtype}')
            return
        profiles = [dict(p) for p in qos] if qos is not None else self._qos.get(topic, [qos_profile_dict()])
        try:
            message_definition(msgtype)
        except Exception as exc:  # rosbags TypesysError: say which type and topic
            raise ValueError(f'topic {topic}: unknown message type {msgtype} ({exc})') from None
        self._topics[topic] = _TopicStats(msgtype, profiles)

    def write_cdr(self, topic: str, msgtype: str, cdr: bytes, log_time_ns: int,
                  publish_time_ns: int | None = None) -> None:
        """Write one serialized message."""
        topic = normalize_topic(topic)
        stats = self._topics.get(topic)
        if stats is None:
            self.add_topic(topic, msgtype)
            stats = self._topics[topic]
        elif msgtype != stats.msgtype and normalize_msgtype(msgtype) != stats.msgtype:
            raise ValueError(f'topic {topic} has type {stats.msgtype}, not {msgtype}')
        self._maybe_split(log_time_ns)
        channel_id = self._channel(topic, stats)
        if self._writer_chunk_empty:
            self._chunk_opened = time.monotonic()
            self._writer_chunk_empty = False
        written = self._stream.tell()
        self._writer.add_message(channel_id, log_time=int(log_time_ns), data=cdr,
                                 publish_time=int(log_time_ns if publish_time_ns is None else publish_time_ns),
                                 sequence=stats.count & 0xFFFFFFFF)
        stats.count += 1
        current = self._files[-1]
        current.count += 1
        current.start_ns = log_time_ns if current.start_ns is None else min(current.start_ns, log_time_ns)
        current.end_ns = max(current.end_ns, log_time_ns)
        if self._stream.tell() != written:   # mcap wrote the full chunk (this message may start the next)
            self._writer_chunk_empty = True
        self.maybe_flush()

    def write(self, topic: str, msgtype: str, msg: Any, log_time_ns: int) -> None:
        """Write a message object (rclpy or rosbags), serialized here."""
        self.write_cdr(topic, msgtype, encode(msgtype, msg), log_time_ns)

    def maybe_flush(self) -> None:
        """Close the chunk in progress if it is older than `flush_interval_s` (bounds crash loss)."""
        if not self._writer_chunk_empty and time.monotonic() - self._chunk_opened > self.flush_interval_s:
            self.flush()

    def flush(self) -> None:
        """Write the chunk in progress to the file now."""
        self._writer.flush()
        self._writer_chunk_empty = True

    @property
    def files(self) -> list[Path]:
        return [f.path for f in self._files]

    @property
    def message_count(self) -> int:
        return sum(f.count for f in self._files)

    @property
    def bytes_written(self) -> int:
        """Bytes in the files so far (closed files plus the current one, chunk in progress excluded)."""
        return self._closed_bytes + (self._stream.tell() if self._stream else 0)

    def close(self) -> None:
        """Finish the current file (summary, footer) and write metadata.yaml."""
        if self._closed:
            return
        self._close_file()
        if not self.single_file:
            write_metadata_yaml(self.path, self._files, self._topics, self.compression, self.metadata)
        self._closed = True

    def __enter__(self) -> 'BagWriter':
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- internals
    def _file_path(self, index: int) -> Path:
        return self.path if self.single_file else self.path / f'{self.path.name}_{index}.mcap'

    def _open_file(self) -> None:
        path = self._file_path(len(self._files))
        self._stream = _UnbufferedFile(path)
        self._writer = Writer(self._stream, chunk_size=self.chunk_size, compression=COMPRESSIONS[self.compression])
        self._writer.start(profile='ros2', library=f'aba_acquisition/{software_version()}')
        self._writer.add_metadata(RUN_METADATA_NAME, {**self.metadata, 'split_index': str(len(self._files))})
        self._channels, self._schemas = {}, {}
        self._files.append(_FileStats(path))
        self._writer_chunk_empty = True

    def _close_file(self) -> None:
        self._writer.finish()
        self._closed_bytes += self._stream.tell()
        self._stream.close()
        self._writer, self._stream = None, None

    def _maybe_split(self, log_time_ns: int) -> None:
        current = self._files[-1]
        if current.count == 0:
            return
        too_big = self.split_size_bytes is not None and self._stream.tell() >= self.split_size_bytes
        too_long = (self.split_duration_ns is not None and current.start_ns is not None
                    and log_time_ns - current.start_ns >= self.split_duration_ns)
        if too_big or too_long:
            self._close_file()
            self._open_file()

    def _channel(self, topic: str, stats: _TopicStats) -> int:
        channel_id = self._channels.get(topic)
        if channel_id is None:
            schema_id = self._schemas.get(stats.msgtype)
            if schema_id is None:
                schema_id = self._writer.register_schema(stats.msgtype, 'ros2msg',
                                                         message_definition(stats.msgtype).encode())
                self._schemas[stats.msgtype] = schema_id
            channel_id = self._writer.register_channel(
                topic, 'cdr', schema_id,
                {'offered_qos_profiles': yaml.safe_dump(stats.qos, default_flow_style=False).strip(),
                 'topic_type_hash': type_hash(stats.msgtype)})
            self._channels[topic] = channel_id
        return channel_id


def write_metadata_yaml(bag_dir: Path, files: Sequence[_FileStats], topics: Mapping[str, _TopicStats],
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
                   'duration': {'nanoseconds': (f.end_ns - f.start_ns) if f.count else 0},
                   'message_count': f.count} for f in files],
        'custom_data': dict(custom_data) or None,
        'ros_distro': 'jazzy',
    }
    target = bag_dir / 'metadata.yaml'
    tmp = target.with_suffix('.yaml.tmp')
    tmp.write_text(yaml.safe_dump({'rosbag2_bagfile_information': info}, sort_keys=False))
    tmp.replace(target)
    return target


class BackgroundWriter:
    """Writes a `BagWriter` on a thread of its own so the caller (an executor) never blocks.

    `submit` only enqueues; a message is dropped (and counted) when the queue holds more than
    `max_queue_bytes`, after a write error, or once free disk space fell below
    `min_free_bytes`: then the bag is closed cleanly (summary, metadata.yaml) and the state
    says why. Memory is bounded by `max_queue_bytes` whatever the run length.
    """

    STATES = ('recording', 'disk_full', 'error', 'closed')

    def __init__(self, writer: BagWriter, max_queue_bytes: int = 64 << 20, min_free_bytes: int = 500 << 20,
                 disk_check_period_s: float = 1.0) -> None:
        import queue
        import threading
        self.writer = writer
        self.max_queue_bytes = int(max_queue_bytes)
        self.min_free_bytes = int(min_free_bytes)
        self.disk_check_period_s = disk_check_period_s
        self.state = 'recording'
        self.error = ''
        self.written = 0
        self.dropped = 0
        self.free_bytes = self._free_bytes()
        self._queued_bytes = 0
        self._lock = threading.Lock()
        self._queue: queue.SimpleQueue = queue.SimpleQueue()
        self._empty = queue.Empty
        self._last_disk_check = 0.0
        self._rate_t0, self._rate_bytes = time.monotonic(), 0
        self._bytes_in = 0
        self._thread = threading.Thread(target=self._run, name='bag-writer', daemon=True)
        self._check_disk()
        self._thread.start()

    def declare(self, topic: str, msgtype: str, qos: Sequence[Mapping] | None = None) -> None:
        """`BagWriter.add_topic` on the writer thread (the writer is not thread-safe)."""
        try:
            message_definition(msgtype)   # an unknown type fails here, in the caller
        except Exception as exc:
            raise ValueError(f'topic {topic}: unknown message type {msgtype} ({exc})') from None
        self._queue.put(('declare', topic, msgtype, qos))

    def submit(self, topic: str, msgtype: str, cdr: bytes, log_time_ns: int) -> bool:
        """Queue one message; False (and counted as dropped) when it cannot be recorded."""
        size = len(cdr)
        with self._lock:
            if self.state != 'recording' or self._queued_bytes + size > self.max_queue_bytes:
                self.dropped += 1
                return False
            self._queued_bytes += size
        self._queue.put(('message', topic, msgtype, cdr, log_time_ns))
        return True

    @property
    def queued_bytes(self) -> int:
        return self._queued_bytes

    def stats(self) -> dict[str, Any]:
        """Counters and the recording rate since the previous call [MB/s of serialized messages]."""
        now = time.monotonic()
        with self._lock:
            rate = (self._bytes_in - self._rate_bytes) / max(now - self._rate_t0, 1e-9) / 1e6
            self._rate_t0, self._rate_bytes = now, self._bytes_in
            return {'state': self.state, 'error': self.error, 'written': self.written, 'dropped': self.dropped,
                    'mb_per_s': rate, 'queued_mb': self._queued_bytes / 1e6,
                    'file_mb': self.writer.bytes_written / 1e6, 'files': len(self.writer.files),
                    'free_disk_mb': self.free_bytes / 1e6}

    def close(self, timeout_s: float = 30.0) -> None:
        """Write what is queued, then close the bag."""
        self._queue.put(None)
        self._thread.join(timeout_s)
        with self._lock:
            if self.state == 'recording':
                self.state = 'closed'

    # -- writer thread
    def _run(self) -> None:
        while True:
            try:
                item = self._queue.get(timeout=0.2)
            except self._empty:
                item = ()
            if item is None:
                break
            if item and item[0] == 'declare':
                if self.state == 'recording':
                    self._guard(lambda: self.writer.add_topic(*item[1:]))
            elif item:
                self._write(item[1:])
            elif self.state == 'recording':
                self._guard(self.writer.maybe_flush)
            self._check_disk()
        self._guard(self.writer.close)

    def _write(self, message: tuple) -> None:
        if self.state == 'recording':
            try:
                self.writer.write_cdr(*message)
            except Exception as exc:   # disk error, bad type: stop, keep what was written
                self._stop('error', f'write failed: {exc}')
            else:
                with self._lock:
                    self.written += 1
                    self._bytes_in += len(message[2])
        with self._lock:
            self._queued_bytes -= len(message[2])
            if self.state != 'recording':
                self.dropped += 1

    def _guard(self, fn) -> None:
        try:
            fn()
        except Exception as exc:
            self._stop('error', f'{getattr(fn, "__name__", "bag operation")} failed: {exc}')

    def _free_bytes(self) -> int:
        import shutil
        target = self.writer.path if self.writer.path.is_dir() else self.writer.path.parent
        return shutil.disk_usage(target).free

    def _check_disk(self) -> None:
        now = time.monotonic()
        if now - self._last_disk_check < self.disk_check_period_s or self.state != 'recording':
            return
        self._last_disk_check = now
        self.free_bytes = self._free_bytes()
        if self.free_bytes < self.min_free_bytes:
            self._stop('disk_full', f'free disk space {self.free_bytes / 1e6:.0f} MB below the limit '
                                    f'{self.min_free_bytes / 1e6:.0f} MB: recording stopped, bag closed')

    def _stop(self, state: str, error: str) -> None:
        with self._lock:
            if self.state != 'recording':
                return
            self.state, self.error = state, error
        try:
            self.writer.close()
        except Exception as exc:
            self.error += f'; closing the bag failed: {exc}'


# ----------------------------------------------------------------------------- reading

def bag_files(source: BagSource) -> list[Path]:
    """The MCAP files of one run in split order: a file, a bag directory, or a list of either.

    A directory lists the files named in metadata.yaml plus any ``*.mcap`` it does not name
    (a killed recording has no metadata.yaml, or an outdated one).
    """
    if isinstance(source, (str, os.PathLike)):
        path = Path(source)
        if path.is_dir():
            listed: list[Path] = []
            meta = path / 'metadata.yaml'
            if meta.exists():
                info = yaml.safe_load(meta.read_text())['rosbag2_bagfile_information']
                listed = [path / Path(p).name for p in info['relative_file_paths']]
            extra = sorted((p for p in path.glob('*.mcap') if p not in listed), key=_split_index)
            files = listed + extra
            if not files:
                raise FileNotFoundError(f'no .mcap file in bag directory {path}')
            return files
        if not path.exists():
            raise FileNotFoundError(f'bag {path} does not exist')
        return [path]
    return [f for item in source for f in bag_files(item)]


def _split_index(path: Path) -> tuple[int, str]:
    match = re.search(r'_(\d+)\.mcap$', path.name)
    return (int(match.group(1)) if match else -1, path.name)


@dataclass
class _ScanState:
    path: Path
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    data_complete: bool = False     # data section end reached: every message is there
    has_footer: bool = False        # summary and footer too: any MCAP reader opens the file
    end_offset: int = 0             # bytes of the file that were usable


def _scan_file(path: Path, state: _ScanState, start_ns: int | None = None,
               end_ns: int | None = None) -> Iterator[Message]:
    """Messages of one MCAP file in file order, stopping cleanly at a truncated or corrupt record.

    A record is used only when all its bytes are in the file; a chunk only when it decompresses
    and its CRC matches. Chunks entirely outside [start_ns, end_ns] are not decompressed when
    the file's summary lists every schema and channel (they may live in a skipped chunk).
    """
    size = path.stat().st_size
    can_skip = (start_ns is not None or end_ns is not None) and _load_summary_channels(path, state)
    with open(path, 'rb') as f:
        if f.read(8) != MCAP_MAGIC:
            raise ValueError(f'{path} is not an MCAP file (bad magic)')
        pos = 8
        while True:
            header = f.read(9)
            if len(header) < 9:
                break
            opcode, length = struct.unpack('<BQ', header)
            if pos + 9 + length > size:
                break
            body = f.read(length)
            pos += 9 + length
            if opcode == Opcode.CHUNK:
                t0, t1 = struct.unpack_from('<QQ', body)
                outside = (end_ns is not None and t0 > end_ns) or (start_ns is not None and t1 < start_ns)
                if can_skip and outside:
                    state.end_offset = pos
                    continue
                try:
                    records = breakup_chunk(Chunk.read(ReadDataStream(io.BytesIO(body))), validate_crc=True)
                except Exception:   # cut or corrupt chunk: everything before it was good
                    break
                for record in records:
                    yield from _handle(record, state, start_ns, end_ns)
            elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL, Opcode.MESSAGE, Opcode.METADATA):
                stream = ReadDataStream(io.BytesIO(body))
                record = Message.read(stream, length) if opcode == Opcode.MESSAGE else \
                    {Opcode.SCHEMA: Schema, Opcode.CHANNEL: Channel, Opcode.METADATA: Metadata}[opcode].read(stream)
                yield from _handle(record, state, start_ns, end_ns)
            state.end_offset = pos
            if opcode in (Opcode.DATA_END, Opcode.FOOTER):
                state.data_complete = True
                f.seek(size - 8)
                state.has_footer = size >= 8 + 9 + 8 and f.read(8) == MCAP_MAGIC
                break


def _load_summary_channels(path: Path, state: _ScanState) -> bool:
    """Fill `state` with the schemas and channels of the file's summary; False without one."""
    from mcap.reader import SeekingReader
    try:
        with open(path, 'rb') as f:
            summary = SeekingReader(f).get_summary()
    except Exception:   # truncated: no footer, no summary
        return False
    if summary is None:
        return False
    state.schemas.update(summary.schemas)
    state.channels.update(summary.channels)
    return True


def _handle(record, state: _ScanState, start_ns: int | None, end_ns: int | None) -> Iterator[Message]:
    if isinstance(record, Message):
        if (start_ns is None or record.log_time >= start_ns) and (end_ns is None or record.log_time <= end_ns):
            yield record
    elif isinstance(record, Schema):
        state.schemas[record.id] = record
    elif isinstance(record, Channel):
        state.channels[record.id] = record
    elif isinstance(record, Metadata):
        state.metadata[record.name] = dict(record.metadata)


def _warn_truncated(state: _ScanState, count: int) -> None:
    warnings.warn(f'{state.path}: file is truncated (no MCAP footer; killed recording or cut copy); '
                  f'read {count} messages up to byte {state.end_offset} of {state.path.stat().st_size}, '
                  f'the rest is lost', TruncatedBagWarning, stacklevel=3)


def read_messages(source: BagSource, topics: Iterable[str] | None = None, start_ns: int | None = None,
                  end_ns: int | None = None) -> Iterator[BagMessage]:
    """Every message of a bag (file, directory or list of one run's files), in file order.

    `topics` selects topics ('aba/raw' or '/aba/raw'); `start_ns`/`end_ns` bound log time
    (inclusive). A truncated file is read up to its last complete chunk, with a
    `TruncatedBagWarning`, and reading goes on with the next file.
    """
    wanted = None if topics is None else {normalize_topic(t) for t in topics}
    for path in bag_files(source):
        state = _ScanState(path)
        count = 0
        for message in _scan_file(path, state, start_ns, end_ns):
            channel = state.channels[message.channel_id]
            if wanted is not None and channel.topic not in wanted:
                continue
            schema = state.schemas.get(channel.schema_id)
            count += 1
            yield BagMessage(channel.topic, schema.name if schema else '', message.log_time, message.data)
        if not state.data_complete:
            _warn_truncated(state, count)


@dataclass
class TopicInfo:
    msgtype: str
    count: int = 0
    qos: list = field(default_factory=list)    # offered QoS profile dicts recorded with the channel


@dataclass
class BagInfo:
    files: list[Path]
    topics: dict[str, TopicInfo]
    message_count: int
    start_ns: int | None
    end_ns: int | None
    metadata: dict[str, dict[str, str]]      # metadata record name -> map (first file's)
    truncated_files: list[Path]              # no footer: only this module (or `repair`) reads them
    size_bytes: int

    @property
    def duration_s(self) -> float:
        return 0.0 if self.start_ns is None else (self.end_ns - self.start_ns) / 1e9

    def summary(self) -> str:
        lines = [f'files: {len(self.files)} ({self.size_bytes / 1e6:.2f} MB)',
                 f'messages: {self.message_count} over {self.duration_s:.3f} s']
        lines += [f'  {t}: {i.count} x {i.msgtype}' for t, i in sorted(self.topics.items())]
        run = self.metadata.get(RUN_METADATA_NAME, {})
        lines += [f'  {k} = {v}' for k, v in run.items()]
        lines += [f'TRUNCATED: {p}' for p in self.truncated_files]
        return '\n'.join(lines)


def _channel_qos(channel: Channel) -> list:
    text = channel.metadata.get('offered_qos_profiles', '')
    try:
        profiles = yaml.safe_load(text) if text else []
    except yaml.YAMLError:
        return []
    return profiles if isinstance(profiles, list) else []


def _file_info(path: Path) -> tuple[dict[str, TopicInfo], int, int | None, int | None,
                                    dict[str, dict[str, str]], bool]:
    """(topics, count, start, end, metadata, has_footer) of one file: from its summary when it has
    one (fast, no chunk decompressed), else by scanning it."""
    from mcap.reader import SeekingReader
    topics: dict[str, TopicInfo] = {}
    try:
        with open(path, 'rb') as f:
            reader = SeekingReader(f)
            summary = reader.get_summary()
            if summary is not None and summary.statistics is not None:
                stats = summary.statistics
                for cid, channel in summary.channels.items():
                    schema = summary.schemas.get(channel.schema_id)
                    info = topics.setdefault(channel.topic, TopicInfo(schema.name if schema else '',
                                                                      qos=_channel_qos(channel)))
                    info.count += stats.channel_message_counts.get(cid, 0)
                metadata = {m.name: dict(m.metadata) for m in reader.iter_metadata()}
                empty = stats.message_count == 0
                return (topics, stats.message_count, None if empty else stats.message_start_time,
                        None if empty else stats.message_end_time, metadata, True)
    except Exception:   # no footer / summary: fall back to scanning what is there
        topics = {}
    state = _ScanState(path)
    count, start, end = 0, None, None
    for message in _scan_file(path, state):
        channel = state.channels[message.channel_id]
        schema = state.schemas.get(channel.schema_id)
        info = topics.setdefault(channel.topic, TopicInfo(schema.name if schema else '', qos=_channel_qos(channel)))
        info.count += 1
        count += 1
        start = message.log_time if start is None else min(start, message.log_time)
        end = message.log_time if end is None else max(end, message.log_time)
    for channel in state.channels.values():   # topics declared without messages
        schema = state.schemas.get(channel.schema_id)
        topics.setdefault(channel.topic, TopicInfo(schema.name if schema else '', qos=_channel_qos(channel)))
    return topics, count, start, end, state.metadata, state.has_footer


def bag_info(source: BagSource) -> BagInfo:
    """Topics (type, count, QoS), time span, run metadata and truncated files of a bag."""
    files = bag_files(source)
    topics: dict[str, TopicInfo] = {}
    metadata: dict[str, dict[str, str]] = {}
    truncated: list[Path] = []
    starts, ends, total = [], [], 0
    for path in files:
        file_topics, count, start, end, file_meta, has_footer = _file_info(path)
        for topic, info in file_topics.items():
            known = topics.setdefault(topic, TopicInfo(info.msgtype, qos=info.qos))
            known.count += info.count
        total += count
        if start is not None:
            starts.append(start)
            ends.append(end)
        for name, data in file_meta.items():
            metadata.setdefault(name, data)
        if not has_footer:
            truncated.append(path)
    return BagInfo(files, topics, total, min(starts, default=None), max(ends, default=None), metadata, truncated,
                   sum(p.stat().st_size for p in files))


def repair(source: BagSource, output: PathLike) -> BagInfo:
    """Rewrite a (possibly truncated) bag into a complete one at `output` (a new file or directory).

    Keeps every message up to each file's last complete chunk, the run metadata and the
    compression; the result has a summary, a footer and (for a directory) metadata.yaml.
    """
    info = bag_info(source)
    run = info.metadata.get(RUN_METADATA_NAME, {})
    run = {k: v for k, v in run.items() if k != 'split_index'}
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', TruncatedBagWarning)   # bag_info reported it already
        with BagWriter(output, {**run, 'repaired_from': str(Path(info.files[0]).parent)}) as writer:
            for topic, topic_info in info.topics.items():
                writer.add_topic(topic, topic_info.msgtype, topic_info.qos or None)
            for m in read_messages(source):
                writer.write_cdr(m.topic, m.msgtype, m.cdr, m.log_time_ns)
    return bag_info(output)


def main(argv: Sequence[str] | None = None) -> int:
    """`python -m aba_acquisition.bag info BAG...` | `repair BAG OUT`."""
    import argparse
    ap = argparse.ArgumentParser(prog='python -m aba_acquisition.bag', description='inspect or repair a bag')
    sub = ap.add_subparsers(dest='command', required=True)
    sub.add_parser('info', help='topics, counts, time span, run metadata').add_argument('bag', nargs='+')
    rep = sub.add_parser('repair', help='rewrite a truncated bag into a complete one')
    rep.add_argument('bag')
    rep.add_argument('output', help='new bag directory (or NAME.mcap)')
    args = ap.parse_args(argv)
    try:
        if args.command == 'info':
            print(bag_info(args.bag[0] if len(args.bag) == 1 else args.bag).summary())
        else:
            print(repair(args.bag, args.output).summary())
    except (FileNotFoundError, FileExistsError, ValueError) as exc:
        print(f'error: {exc}')
        return 2
    return 0


if __name__ == '__main__':
    raise SystemExit(main())
