"""`read_messages`: the messages of a bag, in log-time order where chunks overlap, decoded in the
installed definitions of their types; damage and schema problems reported, the rest read.

Order: messages come in file order, except where chunks overlap in time (the ABA chunks of a
span follow the chunk of the other messages of the same span, `writer`): those are merged by
log time (stable: equal times keep file order), so a player pacing in this order (`aba-play`)
sends them as they were recorded. `deferred=True` leaves the ABA chunks that have an index
record (`block_index`) compressed until a block's samples are asked for.
"""
from __future__ import annotations

import bisect
import dataclasses
import operator
import warnings
from pathlib import Path
from typing import Iterable, Iterator

from mcap.records import Channel, Schema

from .block_index import DeferredBlock
from .reader import FileDamage, ScanState, bag_files, scan_groups
from .schema import BagSchemaError, SchemaUpgrade, TopicSchemaError, schema_upgrade
from .types import BagMessage, BagSchemaWarning, BagSource, CorruptBagWarning, TruncatedBagWarning, normalize_topic


def _warn_damage(state: ScanState, count: int) -> None:
    damage = state.damage
    assert damage is not None   # ScanState.__post_init__ sets it
    category = CorruptBagWarning if damage.corrupt else TruncatedBagWarning
    warnings.warn(f'{damage.describe()}; read {count} messages from the intact part', category, stacklevel=3)


def read_messages(source: BagSource, topics: Iterable[str] | None = None, start_ns: int | None = None,
                  end_ns: int | None = None, damage: list[FileDamage] | None = None,
                  schema_errors: list[TopicSchemaError] | None = None, views: bool = False,
                  deferred: bool = False) -> Iterator[BagMessage]:
    """Every message of a bag (file, directory or list of one run's files), in log-time order where
    chunks overlap in time, else in file order (module docstring).

    `topics` selects topics ('aba/raw' or '/aba/raw'); `start_ns`/`end_ns` bound log time
    (inclusive). A damaged file is read chunk by chunk: damaged chunks are skipped, a truncated
    file is read up to its last complete chunk; each such file gets a `CorruptBagWarning` or
    `TruncatedBagWarning` and a `FileDamage` appended to `damage`, and reading goes on.

    Messages come in the installed definition of their type: a channel whose stored schema
    differs (an older bag) is decoded with the stored one and upgraded (`schema.SchemaUpgrade`).
    A topic whose stored schema is unusable is skipped with one `BagSchemaWarning` and a
    `TopicSchemaError` appended to `schema_errors`; the other topics are read.

    `views`: a message's `cdr` is a read-only memoryview into its decompressed chunk instead of
    a copy (for a reader that keeps few of the bytes, e.g. the batch localizer).
    `deferred`: the ABA blocks of indexed chunks come with a `block_index.DeferredBlock` as `cdr`
    (their header at once, their bytes decompressed when asked for).
    """
    wanted = None if topics is None else {normalize_topic(t) for t in topics}
    for path in bag_files(source):
        yield from _time_ordered(_read_file(path, wanted, start_ns, end_ns, damage, schema_errors, views, deferred))


def _time_ordered(groups: Iterator[tuple[int, int, list[BagMessage]]]) -> Iterator[BagMessage]:
    """The messages of consecutive groups (chunks) in file order, merged by log time where a group
    starts before the previous ones end (stable: equal log times keep file order)."""
    pending: list[BagMessage] = []
    latest = 0
    for start, end, messages in groups:
        if pending and start <= latest:
            merged = sorted(pending + messages, key=_LOG_TIME)
            cut = bisect.bisect_left(merged, start, key=_LOG_TIME)      # nothing later starts before `start`
            yield from merged[:cut]
            pending, latest = merged[cut:], max(latest, end)
        else:
            yield from pending
            pending, latest = messages, end
    yield from pending


_LOG_TIME = operator.itemgetter(2)      # BagMessage.log_time_ns
_new = tuple.__new__                    # a BagMessage without its Python-level __new__ (the hot path)


def _read_file(path: Path, wanted: set[str] | None, start_ns: int | None, end_ns: int | None,
               damage: list[FileDamage] | None, schema_errors: list[TopicSchemaError] | None, views: bool,
               deferred: bool) -> Iterator[tuple[int, int, list[BagMessage]]]:
    """(first, last log time, messages) per chunk of one file (see `read_messages`)."""
    state = ScanState(path)
    assert state.damage is not None   # ScanState.__post_init__ sets it
    file_damage = state.damage

    def report() -> None:       # the file's damage into `damage`, once (also for a deferred chunk
        if damage is not None and all(d is not file_damage for d in damage):     # found damaged later)
            damage.append(file_damage)

    state.report = report
    count = 0
    upgrades: dict[int, SchemaUpgrade | None] = {}       # by channel id
    failed: dict[int, TopicSchemaError] = {}              # unusable schema: the topic is skipped
    undecodable: dict[int, TopicSchemaError] = {}         # single messages skipped
    as_stored: dict[int, tuple[str, str] | None] = {}     # (topic, type) of channels read as they are; None: unwanted
    for t0, t1, messages in scan_groups(path, state, start_ns, end_ns, views, deferred):
        if as_stored.keys() >= {m[0] for m in messages}:    # every channel read as stored: one step each
            out = [_new(BagMessage, (*known, m[2], m[4])) for m in messages if (known := as_stored[m[0]]) is not None]
            count += len(out)
            if out:
                yield t0, t1, out
            continue
        out = []
        for message in messages:
            cid = message.channel_id
            if cid in as_stored:
                known = as_stored[cid]
                if known is not None:
                    count += 1
                    out.append(_new(BagMessage, (known[0], known[1], message.log_time, message.data)))
                continue
            channel = state.channels.get(cid)
            if channel is None:     # its channel record was in a damaged chunk
                state.damage.messages += 1
                continue
            if wanted is not None and channel.topic not in wanted:
                as_stored[cid] = None
                continue
            schema = state.schemas.get(channel.schema_id)
            if cid not in upgrades and cid not in failed:
                up = _upgrade(path, channel, schema)
                if isinstance(up, TopicSchemaError):
                    failed[cid] = up
                else:
                    upgrades[cid] = up
            if cid in failed:
                failed[cid] = dataclasses.replace(failed[cid], messages=failed[cid].messages + 1)
                continue
            up = upgrades[cid]
            if up is None:
                as_stored[cid] = (channel.topic, schema.name if schema else '')
            data = message.data
            try:
                if up is not None:
                    data = up(bytes(data.cdr() if isinstance(data, DeferredBlock) else data))
            except Exception as exc:    # bytes that do not fit the stored definition either
                bad = undecodable.setdefault(cid, TopicSchemaError(
                    str(path), channel.topic, schema.name if schema else '',
                    f'messages that do not decode with the stored definition ({type(exc).__name__})'))
                undecodable[cid] = dataclasses.replace(bad, messages=bad.messages + 1)
                continue
            count += 1
            out.append(BagMessage(channel.topic, schema.name if schema else '', message.log_time, data))
        if out:
            yield t0, t1, out
    for error in [*failed.values(), *undecodable.values()]:
        if schema_errors is not None:
            schema_errors.append(error)
        warnings.warn(f'{error.describe()} ({error.messages})', BagSchemaWarning, stacklevel=2)
    if state.damage.damaged or not state.data_complete:
        if state.damage.truncated_at is None and not state.data_complete:
            state.damage.truncated_at = state.end_offset
        report()
        _warn_damage(state, count)


def _upgrade(path: Path, channel: Channel, schema: Schema | None) -> SchemaUpgrade | TopicSchemaError | None:
    """How a channel's messages are brought to the installed definition (None: as they are)."""
    if schema is None or not schema.data:       # no definition stored: the installed one is all there is
        return None
    try:
        definition = schema.data.decode()
    except UnicodeDecodeError:
        return TopicSchemaError(str(path), channel.topic, schema.name, 'the stored definition is not UTF-8 text')
    up = schema_upgrade(schema.name, schema.encoding, definition)
    if isinstance(up, BagSchemaError):
        return TopicSchemaError(str(path), channel.topic, schema.name, str(up))
    return up if up is not None and up.needed else None
