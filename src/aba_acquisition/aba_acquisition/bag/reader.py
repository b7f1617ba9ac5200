"""Reading bags: the files of a run, every message in file order, recovery of cut or corrupt files."""
from __future__ import annotations

import io
import os
import re
import struct
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterable, Iterator

from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Chunk, Message, Metadata, Schema
from mcap.stream_reader import breakup_chunk

from .metadata import read_metadata_yaml
from .types import MCAP_MAGIC, BagMessage, BagSource, TruncatedBagWarning, normalize_topic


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
                listed = [path / Path(p).name for p in read_metadata_yaml(meta)['relative_file_paths']]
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
class ScanState:
    path: Path
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    metadata: dict[str, dict[str, str]] = field(default_factory=dict)
    data_complete: bool = False     # data section end reached: every message is there
    has_footer: bool = False        # summary and footer too: any MCAP reader opens the file
    end_offset: int = 0             # bytes of the file that were usable


def scan_file(path: Path, state: ScanState, start_ns: int | None = None,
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


def _load_summary_channels(path: Path, state: ScanState) -> bool:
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


def _handle(record, state: ScanState, start_ns: int | None, end_ns: int | None) -> Iterator[Message]:
    if isinstance(record, Message):
        if (start_ns is None or record.log_time >= start_ns) and (end_ns is None or record.log_time <= end_ns):
            yield record
    elif isinstance(record, Schema):
        state.schemas[record.id] = record
    elif isinstance(record, Channel):
        state.channels[record.id] = record
    elif isinstance(record, Metadata):
        state.metadata[record.name] = dict(record.metadata)


def _warn_truncated(state: ScanState, count: int) -> None:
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
        state = ScanState(path)
        count = 0
        for message in scan_file(path, state, start_ns, end_ns):
            channel = state.channels[message.channel_id]
            if wanted is not None and channel.topic not in wanted:
                continue
            schema = state.schemas.get(channel.schema_id)
            count += 1
            yield BagMessage(channel.topic, schema.name if schema else '', message.log_time, message.data)
        if not state.data_complete:
            _warn_truncated(state, count)

