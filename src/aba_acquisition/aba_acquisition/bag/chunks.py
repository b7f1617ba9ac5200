"""A chunk record's records: decompressed once and walked with `struct` (the mcap library's
`breakup_chunk` reads each field through a stream object, most of the cost of reading a bag)."""
from __future__ import annotations

import functools
import io
import struct
import threading
from typing import Any, NamedTuple

import lz4.frame
import zstandard
from isal.isal_zlib import crc32     # zlib's CRC-32 with ISA-L's carry-less multiply: ~6x faster
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.records import Channel, Message, Schema

_CHUNK_FIXED = struct.Struct('<QQQII')       # chunk body: start, end, uncompressed size, crc, compression length
_U64 = struct.Struct('<Q')
_CHUNK_RECORDS: dict[int, Any] = {Opcode.SCHEMA: Schema, Opcode.CHANNEL: Channel}
_RECORD_HEAD = struct.Struct('<BQ')          # opcode, length
_MESSAGE_HEAD = struct.Struct('<HIQQ')       # channel id, sequence, log time, publish time (22 bytes)


class RawMessage(NamedTuple):
    """A message record as read: the fields of mcap's `Message`, made without its Python-level
    ``__init__`` (~1 us each, for every message of a bag)."""
    channel_id: int
    sequence: int
    log_time: int
    publish_time: int
    data: Any       # bytes, a memoryview into its chunk (`views`), or a `DeferredBlock`


new_raw = functools.partial(tuple.__new__, RawMessage)    # RawMessage from one tuple, no __new__ call


def raw_message(m: Message) -> RawMessage:
    return RawMessage(m.channel_id, m.sequence, m.log_time, m.publish_time, m.data)


def chunk_records(body: bytes | memoryview, views: bool = False, in_place: bool = False) -> list | None:
    """The schema, channel and message records (`RawMessage`) of one chunk record body; None when
    it is damaged (CRC, compression, framing). A message's data is a slice of the decompressed
    chunk (`views`: a memoryview slice, no copy). `in_place`: an uncompressed chunk's records are read where they
    are in `body` (not copied; `body` must outlive the messages, e.g. a mapped file kept open)."""
    try:
        _, _, size, crc, name_len = _CHUNK_FIXED.unpack_from(body, 0)
        at = _CHUNK_FIXED.size + name_len
        compression = bytes(body[_CHUNK_FIXED.size:at]).decode()
        (records_len,) = _U64.unpack_from(body, at)
        data: bytes | memoryview
        if in_place and not compression:
            data = memoryview(body)[at + 8:at + 8 + records_len]
            if len(data) != records_len:
                return None
        else:
            with memoryview(body)[at + 8:at + 8 + records_len] as packed:   # released even on interrupt
                if len(packed) != records_len:
                    return None
                data = _DECOMPRESS[compression](packed, size)
        if crc and crc32(data) != crc:  # crc 0: written without one, decoding must do
            return None
        return walk_records(memoryview(data).toreadonly() if views else data)
    except Exception:
        return None


def walk_records(data: bytes | memoryview) -> list | None:
    """Schema, channel and message records of a decompressed chunk (None: broken framing)."""
    out: list = []
    pos, n = 0, len(data)
    head, msg = _RECORD_HEAD.unpack_from, _MESSAGE_HEAD.unpack_from
    while pos < n:
        opcode, length = head(data, pos)
        start, pos = pos + 9, pos + 9 + length
        if pos > n:
            return None
        if opcode == Opcode.MESSAGE:
            out.append(new_raw((*msg(data, start), data[start + 22:pos])))
        elif opcode in (Opcode.SCHEMA, Opcode.CHANNEL):
            out.append(_CHUNK_RECORDS[opcode].read(ReadDataStream(io.BytesIO(bytes(data[start:pos])))))
    return out


_ZSTD = threading.local()   # one decompressor per thread, reused for every chunk (it is not thread-safe)


def _zstd(packed: bytes, size: int) -> bytes:
    d = getattr(_ZSTD, 'd', None)
    if d is None:
        d = _ZSTD.d = zstandard.ZstdDecompressor()
    return d.decompress(packed, max_output_size=size)


def _lz4(packed: bytes, size: int) -> bytes:
    return lz4.frame.decompress(packed)


_DECOMPRESS = {'zstd': _zstd, 'lz4': _lz4, '': lambda packed, size: bytes(packed)}
