"""`BagWriter`: a ROS 2 MCAP bag (one file or a split rosbag2 directory), crash-safe chunks.

The messages of a span (`chunk_size` bytes of one kind or `flush_interval_s`) are written
together: first one chunk of every message but the ABA blocks, then the ABA blocks in chunks
of their own (at most `block_chunk_size` bytes each, compressed with `block_compression`),
each followed by its index record (`block_index`): a reader gets every block's header without
decompressing its chunk.
"""
from __future__ import annotations

import json
import os
import struct
import time
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any, Mapping, Sequence, cast

import yaml
from isal.isal_zlib import crc32
from mcap.opcode import Opcode
from mcap.writer import Writer

from .. import topics
from .block_index import BLOCK_INDEX_NAME, BLOCK_TYPE, BlockHeader, block_header, index_record
from .metadata import FileStats, TopicStats, software_version, write_metadata_yaml
from .types import (COMPRESSIONS, RUN_METADATA_NAME, PathLike, encode, message_definition, normalize_msgtype,
                    normalize_topic, offered_qos, qos_profile_dict, type_hash)


class _UnbufferedFile:
    """Write-through file for mcap.Writer: every record reaches the OS at once (SIGKILL-safe)."""

    def __init__(self, path: Path) -> None:
        self._file = open(path, 'wb', buffering=0)
        self._pos = 0
        self.capture: list[bytes] | None = None    # a copy of what is written, while set

    def write(self, data) -> int:
        view = memoryview(data).cast('B')
        total = len(view)
        if self.capture is not None:
            self.capture.append(bytes(view))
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


class BagWriter:
    """Writes a ROS 2 MCAP bag (see the module docstring for the layout); a context manager.

    `path` ending in ``.mcap`` -> one file; otherwise a rosbag2 directory, split into a new
    ``<bag>_<i>.mcap`` when the current file exceeds `split_size_bytes` or spans more than
    `split_duration_s` of log time. `metadata` (str -> str, e.g. from `run_metadata`) goes into
    every file's ``aba_run`` record and into metadata.yaml's custom_data. `qos` maps a topic to
    its offered QoS profile dicts (`qos_profile_dict`); a topic not in it gets the suite table's publisher
    profile (`aba_acquisition.topics`), any other topic reliable, depth 10. ABA blocks go into
    chunks of their own of at most `block_chunk_size` bytes (uncompressed), compressed with
    `block_compression` (None: `compression`, as the other chunks), each with its index record
    (module docstring).
    """

    def __init__(self, path: PathLike, metadata: Mapping[str, Any] | None = None, compression: str = 'zstd',
                 chunk_size: int = 1 << 20, split_size_bytes: int | None = None,
                 split_duration_s: float | None = None, flush_interval_s: float = 2.0,
                 qos: Mapping[str, Sequence[Mapping]] | None = None, reserve_bytes: int = 0,
                 block_chunk_size: int = 256 << 10, block_compression: str | None = None) -> None:
        block_compression = block_compression or compression
        for name, value in (('compression', compression), ('block_compression', block_compression)):
            if value not in COMPRESSIONS:
                raise ValueError(f'{name} must be one of {sorted(COMPRESSIONS)}, got {value!r}')
        if chunk_size <= 0 or flush_interval_s <= 0 or block_chunk_size <= 0:
            raise ValueError('chunk_size, block_chunk_size and flush_interval_s must be > 0')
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
        self.block_chunk_size = min(int(block_chunk_size), self.chunk_size)
        self.block_compression = block_compression
        self.split_size_bytes = split_size_bytes
        self.split_duration_ns = None if split_duration_s is None else int(split_duration_s * 1e9)
        self.flush_interval_s = flush_interval_s
        self._qos = {normalize_topic(t): [dict(p) for p in v] for t, v in (qos or {}).items()}
        self._topics: dict[str, TopicStats] = {}
        self._files: list[FileStats] = []
        self._writer: Writer | None = None
        self._stream: _UnbufferedFile | None = None
        self._channels: dict[str, int] = {}
        self._schemas: dict[str, int] = {}
        self._span_opened = 0.0
        self._file_start_ns: int | None = None       # log time of the current file's first message
        self._pending: list[_Pending] = []           # the span in progress: other messages ...
        self._pending_blocks: list[_Pending] = []    # ... and ABA blocks (with their headers)
        self._pending_bytes = [0, 0]                 # record bytes of each
        self._closed_bytes = 0
        self._closed = False
        self._failed = ''
        self._durable_offset = 0
        self._durable_file: tuple[int, int | None, int] = (0, None, 0)
        self._durable_topics: dict[str, int] = {}
        self._reserve = _make_reserve(self.path, reserve_bytes)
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
        if qos is None:   # what the writer was given, else the suite's table, else reliable depth 10
            suite = topics.by_name(topic)
            qos = self._qos.get(topic, offered_qos(suite.qos) if suite else [qos_profile_dict()])
        profiles = [dict(p) for p in qos]
        try:
            message_definition(msgtype)
        except Exception as exc:  # rosbags TypesysError: say which type and topic
            raise ValueError(f'topic {topic}: unknown message type {msgtype} ({exc})') from None
        self._topics[topic] = TopicStats(msgtype, profiles)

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
        if self._failed:
            raise OSError(f'bag {self.path} was abandoned after a write error: {self._failed}')
        with self._abandon_on_oserror():
            self._add(topic, stats, cdr, log_time_ns, publish_time_ns)

    def _add(self, topic: str, stats: TopicStats, cdr: bytes, log_time_ns: int, publish_time_ns: int | None) -> None:
        self._maybe_split(log_time_ns)
        self._channel(topic, stats)     # its channel record goes into a chunk of the other messages
        header = _header(cdr, log_time_ns) if stats.msgtype == BLOCK_TYPE else None
        if not self._pending and not self._pending_blocks:
            self._span_opened = time.monotonic()
        if self._file_start_ns is None:
            self._file_start_ns = int(log_time_ns)
        kind = int(header is not None)
        (self._pending_blocks if kind else self._pending).append(
            (topic, stats, bytes(cdr), int(log_time_ns),
             int(log_time_ns if publish_time_ns is None else publish_time_ns), header))
        self._pending_bytes[kind] += len(cdr) + 31      # record bytes as mcap's chunk builder counts them
        if self._pending_bytes[kind] >= self.chunk_size:
            self._write_span()
        self.maybe_flush()

    def _write_span(self) -> None:
        """The span in progress into the file: a chunk of the other messages, then the ABA blocks
        in chunks of at most `block_chunk_size` bytes, each followed by its index record."""
        assert self._writer is not None and self._stream is not None   # open until close/abandon
        if self._pending:
            for p in self._pending:
                self._to_writer(p)
            self._writer.flush()
            self._pending.clear()
            self._mark_durable()
        group: list[_Pending] = []
        size = 0
        for p in self._pending_blocks:
            if group and size + len(p[2]) + 31 > self.block_chunk_size:
                self._write_blocks(group)
                group, size = [], 0
            group.append(p)
            size += len(p[2]) + 31
        if group:
            self._write_blocks(group)
        self._pending_blocks.clear()
        self._pending_bytes = [0, 0]

    def _write_blocks(self, group: list[_Pending]) -> None:
        """One chunk of ABA blocks and its index record (none if mcap split the chunk)."""
        assert self._writer is not None and self._stream is not None
        start = self._stream.tell()
        self._stream.capture = []
        try:
            with _chunk_compression(self._writer, self.block_compression):   # also a chunk mcap splits off
                for p in group:
                    self._to_writer(p)
                self._writer.flush()
            written = b''.join(self._stream.capture)
        finally:
            self._stream.capture = None
        chunk_end = _single_chunk_end(written)
        if chunk_end is not None:
            headers = [p[5] for p in group]
            self._writer.add_metadata(BLOCK_INDEX_NAME, index_record(
                start, crc32(written[:chunk_end]), headers, [self._channels[p[0]] for p in group]))  # type: ignore[arg-type]  # blocks have headers
        self._mark_durable()

    def _to_writer(self, p: _Pending) -> None:
        topic, stats, cdr, log_time_ns, publish_time_ns, _ = p
        assert self._writer is not None
        self._writer.add_message(self._channels[topic], log_time=log_time_ns, data=cdr,
                                 publish_time=publish_time_ns, sequence=stats.count & 0xFFFFFFFF)
        stats.count += 1
        current = self._files[-1]
        current.count += 1
        current.start_ns = log_time_ns if current.start_ns is None else min(current.start_ns, log_time_ns)
        current.end_ns = max(current.end_ns, log_time_ns)

    def write(self, topic: str, msgtype: str, msg: Any, log_time_ns: int) -> None:
        """Write a message object (rclpy or rosbags), serialized here."""
        self.write_cdr(topic, msgtype, encode(msgtype, msg), log_time_ns)

    def add_metadata(self, name: str, data: Mapping[str, str]) -> None:
        """An extra MCAP metadata record `name` in the current file (e.g. `repair`'s account of what
        it skipped); a directory bag also gets it in metadata.yaml's custom_data (as JSON)."""
        assert self._writer is not None
        self._writer.add_metadata(name, {str(k): str(v) for k, v in data.items()})
        self.metadata[name] = json.dumps(dict(data), sort_keys=True)

    def maybe_flush(self) -> None:
        """Write the span in progress if it is older than `flush_interval_s` (bounds crash loss)."""
        if (self._pending or self._pending_blocks) and time.monotonic() - self._span_opened > self.flush_interval_s:
            self.flush()

    def flush(self) -> None:
        """Write the span in progress to the file now."""
        if self._failed:
            return
        with self._abandon_on_oserror():
            self._write_span()

    @property
    def files(self) -> list[Path]:
        return [f.path for f in self._files]

    @property
    def message_count(self) -> int:
        return sum(f.count for f in self._files) + len(self._pending) + len(self._pending_blocks)

    @property
    def durable_count(self) -> int:
        """Messages in complete chunks on disk (what a reader finds if the process dies now)."""
        if self._failed or self._closed:    # the counts were set back to what the files hold
            return sum(f.count for f in self._files)
        return sum(f.count for f in self._files[:-1]) + self._durable_file[0]

    @property
    def failed(self) -> str:
        """'' or the write error after which the bag was abandoned (see `_abandon`)."""
        return self._failed

    @property
    def bytes_written(self) -> int:
        """Bytes in the files so far (closed files plus the current one, span in progress excluded)."""
        return self._closed_bytes + (self._stream.tell() if self._stream else 0)

    def close(self) -> None:
        """Finish the current file (summary, footer) and write metadata.yaml."""
        if self._closed:
            return
        if not self._failed:
            with self._abandon_on_oserror():
                self._close_file()
                if not self.single_file:
                    write_metadata_yaml(self.path, self._files, self._topics, self.compression, self.metadata)
                self._closed = True
                _remove_reserve(self._reserve)

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    # -- internals
    def _file_path(self, index: int) -> Path:
        return self.path if self.single_file else self.path / f'{self.path.name}_{index}.mcap'

    def _open_file(self) -> None:
        path = self._file_path(len(self._files))
        self._files.append(FileStats(path))
        self._durable_offset, self._durable_file = 0, (0, None, 0)
        self._stream = _UnbufferedFile(path)
        self._writer = Writer(cast(IO[bytes], self._stream), chunk_size=self.chunk_size,
                              compression=COMPRESSIONS[self.compression])
        self._writer.start(profile='ros2', library=f'aba_acquisition/{software_version()}')
        self._writer.add_metadata(RUN_METADATA_NAME, {**self.metadata, 'split_index': str(len(self._files) - 1)})
        self._channels, self._schemas = {}, {}
        self._file_start_ns = None
        self._mark_durable()

    def _mark_durable(self) -> None:
        """Everything written so far is on disk in complete records: remember it (see `_abandon`)."""
        current = self._files[-1]
        self._durable_offset = self._stream.tell() if self._stream else 0
        self._durable_file = (current.count, current.start_ns, current.end_ns)
        self._durable_topics = {t: s.count for t, s in self._topics.items()}

    @contextmanager
    def _abandon_on_oserror(self):
        try:
            yield
        except OSError as exc:
            self._abandon(exc)
            raise

    def _abandon(self, exc: OSError) -> None:
        """After a write error (full disk): keep the bag as far as it is on disk.

        The current file is cut back to its last complete chunk (a reader and `repair` read it
        like a killed recording's), the reserve file is deleted to make room, and a directory
        bag gets a metadata.yaml with the counts of what the files hold and the error in
        `custom_data['recording_error']`. `failed` then says what happened and what was kept.
        """
        if self._failed:
            return
        self._failed = f'write failed: {exc}'
        self._closed = True
        _remove_reserve(self._reserve)
        current = self._files[-1]
        current.count, current.start_ns, current.end_ns = self._durable_file
        for topic, stats in self._topics.items():
            stats.count = self._durable_topics.get(topic, 0)
        kept = [f'bag kept up to its last complete chunk ({self.durable_count} messages)']
        try:
            if self._stream is not None:
                self._stream.close()
            if self._durable_offset == 0:   # not even its header made it: no file rather than a broken one
                current.path.unlink(missing_ok=True)
                self._files.pop()
            elif self._stream is not None:
                os.truncate(current.path, self._durable_offset)
        except OSError as err:
            kept.append(f'cutting {current.path.name} back failed: {err}')
        self._writer, self._stream = None, None
        if not self.single_file:
            try:
                write_metadata_yaml(self.path, self._files, self._topics, self.compression,
                                    {**self.metadata, 'recording_error': self._failed})
                kept.append('metadata.yaml written')
            except OSError as err:
                kept.append(f'metadata.yaml not written: {err}')
        self._failed += ('; ' + ', '.join(kept)
                         + '; no MCAP footer (`python -m aba_acquisition.bag repair` completes it)')


    def _close_file(self) -> None:
        assert self._writer is not None and self._stream is not None
        self._write_span()
        self._writer.finish()
        self._mark_durable()
        self._closed_bytes += self._stream.tell()
        self._stream.close()
        self._writer, self._stream = None, None

    def _maybe_split(self, log_time_ns: int) -> None:
        current = self._files[-1]
        if current.count == 0 and not self._pending and not self._pending_blocks:
            return
        assert self._stream is not None
        too_big = self.split_size_bytes is not None and self._stream.tell() >= self.split_size_bytes
        too_long = (self.split_duration_ns is not None and self._file_start_ns is not None
                    and log_time_ns - self._file_start_ns >= self.split_duration_ns)
        if too_big or too_long:
            self._close_file()
            self._open_file()

    def _channel(self, topic: str, stats: TopicStats) -> int:
        channel_id = self._channels.get(topic)
        if channel_id is None:
            assert self._writer is not None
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



_Pending = tuple[str, TopicStats, bytes, int, int, 'BlockHeader | None']   # a message not written yet


def _header(cdr: bytes, log_time_ns: int) -> BlockHeader | None:
    """The block's header for its index; None (an ordinary message then) if it does not decode."""
    try:
        return block_header(cdr, log_time_ns)
    except Exception:
        return None


@contextmanager
def _chunk_compression(writer: Writer, compression: str):
    """The chunks `writer` finishes meanwhile compressed with `compression` (mcap's Writer takes
    one compression for the file and reads it when it finishes a chunk; MCAP itself names the
    compression per chunk, and every reader goes by that)."""
    attribute = '_Writer__compression'      # mcap.writer.Writer's private field (mcap pinned, requirements.lock)
    before = getattr(writer, attribute)
    setattr(writer, attribute, COMPRESSIONS[compression])
    try:
        yield
    finally:
        setattr(writer, attribute, before)


def _single_chunk_end(written: bytes) -> int | None:
    """End of the chunk record `written` starts with, if it holds one chunk and its message indexes."""
    pos, end = 0, None
    while pos + 9 <= len(written):
        opcode, length = struct.unpack_from('<BQ', written, pos)
        if (opcode == Opcode.CHUNK) != (pos == 0) or opcode not in (Opcode.CHUNK, Opcode.MESSAGE_INDEX):
            return None
        pos += 9 + length
        end = pos if end is None else end
    return end if pos == len(written) else None


def _make_reserve(path: Path, nbytes: int) -> Path | None:
    """A file of `nbytes` next to the bag, deleted after a write error so that the bag can still be
    cut back and its metadata.yaml written on a full disk (and deleted when the bag is closed)."""
    if nbytes <= 0:
        return None
    reserve = path / '.reserve' if path.suffix != '.mcap' else path.with_name(path.name + '.reserve')
    reserve.parent.mkdir(parents=True, exist_ok=True)
    with open(reserve, 'wb') as f:
        f.write(b'\0' * nbytes)
    return reserve


def _remove_reserve(reserve: Path | None) -> None:
    if reserve is not None:
        reserve.unlink(missing_ok=True)
