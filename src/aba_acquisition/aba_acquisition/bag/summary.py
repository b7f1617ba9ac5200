"""A file's MCAP summary and metadata records read with `struct` (the mcap library reads each field
through a stream object: with a chunk index per ABA chunk and an index record per ABA chunk,
`block_index`, that became most of the cost of opening a 7-minute bag)."""
from __future__ import annotations

import io
import os
import struct
from dataclasses import dataclass, field
from pathlib import Path

from isal.isal_zlib import crc32
from mcap.data_stream import ReadDataStream
from mcap.exceptions import McapError
from mcap.opcode import Opcode
from mcap.records import Channel, ChunkIndex, Schema, Statistics

from .types import MCAP_MAGIC

_FOOTER = struct.Struct('<BQQQI')            # opcode, length, summary start, summary offset start, crc
_U32 = struct.Struct('<I')
_U64 = struct.Struct('<Q')
_CHUNK_INDEX_HEAD = struct.Struct('<QQQQI')  # start, end, chunk offset, chunk length, offsets map bytes


@dataclass
class Summary:
    schemas: dict[int, Schema] = field(default_factory=dict)
    channels: dict[int, Channel] = field(default_factory=dict)
    chunk_indexes: list[ChunkIndex] = field(default_factory=list)
    statistics: Statistics | None = None


def read_summary(path: Path) -> Summary | None:
    """The schemas, channels, chunk indexes (their message index offsets left out) and statistics
    of a file's summary section; None without a footer or a summary, or if it is damaged (its
    CRC in the footer, when the writer computed one, does not match, or it does not parse)."""
    try:
        with open(path, 'rb') as f:
            size = f.seek(0, os.SEEK_END)
            tail = _FOOTER.size + len(MCAP_MAGIC)
            if size < 8 + tail:
                return None
            f.seek(size - tail)
            footer = f.read(tail)
            opcode, _, start, offsets_start, crc = _FOOTER.unpack_from(footer)
            if opcode != Opcode.FOOTER or footer[_FOOTER.size:] != MCAP_MAGIC or not 8 <= start < size - tail:
                return None
            f.seek(start)
            section = f.read(size - tail - start)
    except OSError:
        return None
    if crc and crc32(section + footer[:_FOOTER.size - 4]) != crc:    # the footer's CRC of the summary
        return None
    stop = offsets_start or size - tail
    if not start <= stop <= size - tail:
        return None
    data = section[:stop - start]
    out = Summary()
    pos = 0
    try:
        while pos < len(data):
            opcode, length = struct.unpack_from('<BQ', data, pos)
            body, pos = pos + 9, pos + 9 + length
            if pos > len(data):
                return None
            if opcode == Opcode.CHUNK_INDEX:
                out.chunk_indexes.append(_chunk_index(data, body))
            elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL, Opcode.STATISTICS):
                stream = ReadDataStream(io.BytesIO(data[body:pos]))
                if opcode == Opcode.SCHEMA:
                    schema = Schema.read(stream)
                    out.schemas[schema.id] = schema
                elif opcode == Opcode.CHANNEL:
                    channel = Channel.read(stream)
                    out.channels[channel.id] = channel
                else:
                    out.statistics = Statistics.read(stream)
    except (struct.error, ValueError, UnicodeDecodeError, EOFError, McapError):
        return None
    return out


def _chunk_index(data: bytes, pos: int) -> ChunkIndex:
    t0, t1, offset, length, map_len = _CHUNK_INDEX_HEAD.unpack_from(data, pos)
    pos += _CHUNK_INDEX_HEAD.size + map_len
    (index_len,) = _U64.unpack_from(data, pos)
    (name_len,) = _U32.unpack_from(data, pos + 8)
    compression = data[pos + 12:pos + 12 + name_len].decode()
    compressed, uncompressed = struct.unpack_from('<QQ', data, pos + 12 + name_len)
    return ChunkIndex(message_start_time=t0, message_end_time=t1, chunk_start_offset=offset, chunk_length=length,
                      message_index_offsets={}, message_index_length=index_len, compression=compression,
                      compressed_size=compressed, uncompressed_size=uncompressed)


def metadata_record(buf, pos: int, end: int) -> tuple[str, dict[str, str]]:
    """(name, map) of the metadata record whose body is buf[pos:end] (ValueError: damaged)."""
    try:
        (n,) = _U32.unpack_from(buf, pos)
        name = bytes(buf[pos + 4:pos + 4 + n]).decode()
        pos += 4 + n
        (map_len,) = _U32.unpack_from(buf, pos)
        pos += 4
        stop = pos + map_len
        if stop > end:
            raise ValueError('metadata map runs past its record')
        out = {}
        while pos < stop:
            (k,) = _U32.unpack_from(buf, pos)
            key = bytes(buf[pos + 4:pos + 4 + k]).decode()
            pos += 4 + k
            (v,) = _U32.unpack_from(buf, pos)
            out[key] = bytes(buf[pos + 4:pos + 4 + v]).decode()
            pos += 4 + v
        if pos != stop:
            raise ValueError('metadata map does not end where its length says')
        return name, out
    except (struct.error, UnicodeDecodeError) as exc:
        raise ValueError(f'damaged metadata record: {exc}') from None
