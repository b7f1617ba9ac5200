"""`bag_info` (topics, counts, span, run metadata of a bag) and `repair` (rewrite into a complete bag)."""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from pathlib import Path

import yaml
from mcap.records import Channel

from .messages import read_messages
from .summary import metadata_record
from .block_index import BLOCK_INDEX_NAME
from .reader import FileDamage, ScanState, bag_files, scan_file
from .types import REPAIR_METADATA_NAME, RUN_METADATA_NAME, BagDamageWarning, BagSource, PathLike
from .writer import BagWriter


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
    damage: list[FileDamage] = field(default_factory=list)   # what a scan skipped (verify / repair)

    @property
    def duration_s(self) -> float:
        return 0.0 if self.start_ns is None or self.end_ns is None else (self.end_ns - self.start_ns) / 1e9

    def summary(self) -> str:
        lines = [f'files: {len(self.files)} ({self.size_bytes / 1e6:.2f} MB)',
                 f'messages: {self.message_count} over {self.duration_s:.3f} s']
        lines += [f'  {t}: {i.count} x {i.msgtype}' for t, i in sorted(self.topics.items())]
        run = self.metadata.get(RUN_METADATA_NAME, {})
        lines += [f'  {k} = {v}' for k, v in run.items()]
        lines += [f'TRUNCATED: {p}' for p in self.truncated_files]
        lines += [f'DAMAGED: {d.describe()}' for d in self.damage if d.corrupt]
        if REPAIR_METADATA_NAME in self.metadata:
            lines.append(f'REPAIRED, skipped: {self.metadata[REPAIR_METADATA_NAME].get("skipped", "")}')
        return '\n'.join(lines)


def _channel_qos(channel: Channel) -> list:
    text = channel.metadata.get('offered_qos_profiles', '')
    try:
        profiles = yaml.safe_load(text) if text else []
    except yaml.YAMLError:
        return []
    return profiles if isinstance(profiles, list) else []


def _metadata(f, indexes) -> dict[str, dict[str, str]]:
    """The file's metadata records but the ABA chunks' index records (`block_index`), read alone."""
    out = {}
    for index in indexes:
        if index.name != BLOCK_INDEX_NAME:
            f.seek(index.offset)
            record = f.read(index.length)
            name, data = metadata_record(record, 9, len(record))
            out[name] = data
    return out


def _file_info(path: Path, verify: bool = False) -> tuple[dict[str, TopicInfo], int, int | None, int | None,
                                                         dict[str, dict[str, str]], bool, FileDamage]:
    """(topics, count, start, end, metadata, has_footer, damage) of one file: from its summary when
    it has one and `verify` is off (fast, no chunk decompressed), else by scanning it."""
    from mcap.reader import SeekingReader
    topics: dict[str, TopicInfo] = {}
    try:
        if verify:
            raise LookupError('verify: scan every chunk')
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
                metadata = _metadata(f, summary.metadata_indexes)
                empty = stats.message_count == 0
                return (topics, stats.message_count, None if empty else stats.message_start_time,
                        None if empty else stats.message_end_time, metadata, True, FileDamage(path))
    except Exception:   # no footer / summary: fall back to scanning what is there
        topics = {}
    state = ScanState(path)
    count, start, end = 0, None, None
    for message in scan_file(path, state):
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
    assert state.damage is not None   # ScanState.__post_init__ sets it
    return topics, count, start, end, state.metadata, state.has_footer, state.damage


def bag_info(source: BagSource, verify: bool = False) -> BagInfo:
    """Topics (type, count, QoS), time span, run metadata and truncated files of a bag.

    Files with a footer are described by their summary unless `verify`: then every chunk is read
    and checked, and `damage` lists what is damaged (files without a footer are always scanned).
    """
    files = bag_files(source)
    damage: list[FileDamage] = []
    topics: dict[str, TopicInfo] = {}
    metadata: dict[str, dict[str, str]] = {}
    truncated: list[Path] = []
    starts: list[int] = []
    ends: list[int] = []
    total = 0
    for path in files:
        file_topics, count, start, end, file_meta, has_footer, file_damage = _file_info(path, verify)
        if file_damage.corrupt:
            damage.append(file_damage)
        for topic, info in file_topics.items():
            known = topics.setdefault(topic, TopicInfo(info.msgtype, qos=info.qos))
            known.count += info.count
        total += count
        if start is not None and end is not None:   # both or neither
            starts.append(start)
            ends.append(end)
        for name, data in file_meta.items():
            metadata.setdefault(name, data)
        if not has_footer:
            truncated.append(path)
    return BagInfo(files, topics, total, min(starts, default=None), max(ends, default=None), metadata, truncated,
                   sum(p.stat().st_size for p in files), damage)


def repair(source: BagSource, output: PathLike) -> BagInfo:
    """Rewrite a truncated or damaged bag into a complete one at `output` (a new file or directory).

    Keeps every message of every intact chunk (a truncated file up to its last complete chunk),
    the run metadata and the compression; the result has a summary, a footer and (for a
    directory) metadata.yaml. What was skipped is returned in the result's `damage` and marked
    in a metadata record ``aba_repair``.
    """
    info = bag_info(source)
    run = info.metadata.get(RUN_METADATA_NAME, {})
    run = {k: v for k, v in run.items() if k != 'split_index'}
    damage: list[FileDamage] = []
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', BagDamageWarning)   # returned in `damage` instead
        with BagWriter(output, {**run, 'repaired_from': str(Path(info.files[0]).parent)}) as writer:
            for topic, topic_info in info.topics.items():
                writer.add_topic(topic, topic_info.msgtype, topic_info.qos or None)
            for m in read_messages(source, damage=damage):
                writer.write_cdr(m.topic, m.msgtype, m.cdr, m.log_time_ns)
            if damage:
                writer.add_metadata(REPAIR_METADATA_NAME, {'skipped': '; '.join(d.describe() for d in damage),
                                                           'messages_skipped': str(sum(d.messages for d in damage))})
    result = bag_info(output)
    result.damage = damage
    return result

