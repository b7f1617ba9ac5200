"""ABA blocks in chunks of their own with an index record (`bag.block_index`): what independent
readers see, the headers without decompressing, damage, truncation, and the order messages come in."""
import struct
import warnings

import numpy as np
import pytest
from mcap.reader import make_reader
from rosbags.highlevel import AnyReader

from aba_acquisition import bag
from aba_acquisition.bag.block_index import (BLOCK_INDEX_NAME, ChunkDecodeError, DeferredBlock, DeferredChunk,
                                             parse_index)
from aba_acquisition.cli_play import paced
from aba_acquisition.msg_conv import block_from_msg, block_to_msg
from test_bag import make_block, write_run

N_BLOCKS = 24


@pytest.fixture
def run(tmp_path):
    path = tmp_path / 'run.mcap'
    span = 3 * (len(bag.encode('aba_msgs/msg/AbaBlock', block_to_msg(make_block(0)))) + 31)   # record bytes
    write_run(path, n_blocks=N_BLOCKS, chunk_size=span, block_chunk_size=span)    # 3 blocks per span and ABA chunk
    return path


def indexes(path):
    """(chunk offset, index) of every index record, in file order."""
    with open(path, 'rb') as f:
        reader = make_reader(f)
        found = [parse_index(m.metadata) for m in reader.iter_metadata() if m.name == BLOCK_INDEX_NAME]
    return sorted((i.chunk_offset, i) for i in found)


def independent(path):
    """(topic, log time, bytes) of every message as mcap and as rosbags read them, each sorted."""
    with open(path, 'rb') as f:
        reader = make_reader(f)
        channels = reader.get_summary().channels
        theirs = sorted((channels[m.channel_id].topic, m.log_time, bytes(m.data))
                        for _, _, m in reader.iter_messages(log_time_order=False))
    with AnyReader([path], default_typestore=bag.typestore()) as r:
        rosbags = sorted((c.topic, t, bytes(raw)) for c, t, raw in r.messages())
    return theirs, rosbags


def test_independent_readers_see_the_same_topics_and_messages(run):
    ours = sorted((m.topic, m.log_time_ns, bytes(m.cdr)) for m in bag.read_messages(run))
    theirs, rosbags = independent(run)
    assert {t for t, _, _ in rosbags} == {'/aba/raw', '/tacho', '/gps/fix'}
    assert ours == theirs == rosbags and len(ours) == 3 * N_BLOCKS
    info = bag.bag_info(run)
    assert set(info.metadata) == {'aba_run'} and info.topics['/aba/raw'].count == N_BLOCKS


def test_every_aba_chunk_holds_blocks_only_and_its_index_lists_their_headers(run):
    found = indexes(run)
    assert len(found) == N_BLOCKS // 3
    blocks = {m.log_time_ns: block_from_msg(bag.decode(m.msgtype, m.cdr)) for m in bag.read_messages(run, ['aba/raw'])}
    with open(run, 'rb') as f:
        reader = make_reader(f)
        chunks = {c.chunk_start_offset: c for c in reader.get_summary().chunk_indexes}
        aba_id = next(c.id for c in reader.get_summary().channels.values() if c.topic == '/aba/raw')
        for offset, index in found:
            assert set(chunks[offset].message_index_offsets) == {aba_id}       # nothing but blocks in it
            for h in index.headers:
                b = blocks[h.log_time_ns]
                assert (h.stamp_ns, h.sequence, h.first_sample_index, h.sample_rate_hz, h.samples_per_channel) == \
                       (b.stamp_ns, b.sequence, b.first_sample_index, b.sample_rate_hz, b.n_samples)
                assert h.clipped == tuple(b.clipped) and [c[0] for c in h.layout[1]] == [c.name for c in b.channels]
    assert sorted(h.log_time_ns for _, i in found for h in i.headers) == sorted(blocks)


def test_deferred_reading_decompresses_only_the_chunks_asked_for(run):
    full = list(bag.read_messages(run))
    DeferredChunk.decompressions = 0
    lazy = list(bag.read_messages(run, deferred=True))
    assert DeferredChunk.decompressions == 0
    assert [(m.topic, m.log_time_ns) for m in lazy] == [(m.topic, m.log_time_ns) for m in full]
    blocks = [m for m in lazy if isinstance(m.cdr, DeferredBlock)]
    assert len(blocks) == N_BLOCKS
    assert bytes(blocks[4].cdr.cdr()) == bytes(next(m.cdr for m in full if m.log_time_ns == blocks[4].log_time_ns))
    assert DeferredChunk.decompressions == 1
    blocks[5].cdr.cdr()                            # same chunk (3 blocks each): kept, not decompressed again
    assert DeferredChunk.decompressions == 1
    for m in blocks:
        assert bytes(m.cdr.cdr()) == bytes(next(f.cdr for f in full if f.log_time_ns == m.log_time_ns))
    assert DeferredChunk.decompressions == N_BLOCKS // 3


def test_a_damaged_aba_chunk_is_counted_when_read_and_never_decompressed(run, tmp_path):
    """Eager reading skips a damaged ABA chunk while scanning; deferred reading does not look at it
    until a block's samples are asked for: then every block of that chunk raises `ChunkDecodeError`
    (warned once), the chunk is counted in the `FileDamage` given to `read_messages`, and it is
    never decompressed; the other chunks' blocks are intact."""
    offset, index = indexes(run)[2]
    data = bytearray(run.read_bytes())
    data[offset + 9 + 80] ^= 0xFF                     # inside the chunk's records
    bad = tmp_path / 'bad.mcap'
    bad.write_bytes(bytes(data))
    full = {m.log_time_ns: bytes(m.cdr) for m in bag.read_messages(run, ['aba/raw'])}
    lost = {h.log_time_ns for h in index.headers}

    damage = []
    with pytest.warns(bag.CorruptBagWarning):
        got = list(bag.read_messages(bad, damage=damage))
    assert damage[0].chunks == 1 and damage[0].messages == len(index.headers) == 3 and damage[0].messages_known
    assert [m.log_time_ns for m in got if m.topic == '/aba/raw'] == sorted(set(full) - lost)

    DeferredChunk.decompressions = 0
    damage = []
    with warnings.catch_warnings():
        warnings.simplefilter('error')                # nothing read yet: nothing known to be lost
        blocks = [m for m in bag.read_messages(bad, damage=damage, deferred=True) if isinstance(m.cdr, DeferredBlock)]
    assert damage == [] and [m.log_time_ns for m in blocks] == sorted(full)
    with pytest.warns(bag.CorruptBagWarning, match='damaged') as warned:
        for m in blocks:
            if m.log_time_ns in lost:
                with pytest.raises(ChunkDecodeError):
                    m.cdr.cdr()
            else:
                assert bytes(m.cdr.cdr()) == full[m.log_time_ns]
    assert len(warned) == 1 and DeferredChunk.decompressions == N_BLOCKS // 3 - 1
    assert len(damage) == 1 and damage[0].chunks == 1 and damage[0].offsets == [offset]
    assert damage[0].messages == 3 and damage[0].messages_known


def test_a_damaged_index_record_is_not_used_and_its_chunk_read_as_it_is(run, tmp_path):
    data = bytearray(run.read_bytes())
    key = struct.pack('<I', 6) + b'blocks'            # the map key, then its value
    digit = data.index(b'[[', data.index(key)) + 2     # the first block's log time in the first index record
    data[digit] = ord('2') if data[digit] == ord('1') else ord('1')
    bad = tmp_path / 'bad_index.mcap'
    bad.write_bytes(bytes(data))
    got = list(bag.read_messages(bad, deferred=True))
    eager = [m for m in got if m.topic == '/aba/raw' and not isinstance(m.cdr, DeferredBlock)]
    full = list(bag.read_messages(run))
    assert [bytes(m.cdr) for m in eager] == [bytes(m.cdr) for m in full if m.topic == '/aba/raw'][:3]
    assert [(m.topic, m.log_time_ns) for m in got] == [(m.topic, m.log_time_ns) for m in full]


def test_a_file_cut_between_an_aba_chunk_and_its_index_loses_no_block(run, tmp_path):
    offset, _ = indexes(run)[3]
    data = run.read_bytes()
    end = offset + 9 + struct.unpack_from('<Q', data, offset + 1)[0]
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(data[:end])                       # the chunk complete, its message indexes and index gone
    with pytest.warns(bag.TruncatedBagWarning):
        eager = list(bag.read_messages(cut))
    with pytest.warns(bag.TruncatedBagWarning):
        lazy = list(bag.read_messages(cut, deferred=True))
    assert [m.log_time_ns for m in lazy] == [m.log_time_ns for m in eager]
    blocks = [m for m in lazy if m.topic == '/aba/raw']
    assert len(blocks) == 4 * 3                       # the fourth ABA chunk read without its index
    assert [isinstance(m.cdr, DeferredBlock) for m in blocks] == [True] * 9 + [False] * 3


def test_messages_come_in_log_time_order_and_play_paces_them_without_bursts(run):
    """File order is not log-time order (a span's ABA chunks follow its other messages): the reader
    merges them, so `paced` never sleeps less than the recorded gaps say."""
    with open(run, 'rb') as f:
        file_order = [m.log_time for _, _, m in make_reader(f).iter_messages(log_time_order=False)]
    assert file_order != sorted(file_order)
    times = [m.log_time_ns for m in bag.read_messages(run)]
    assert times == sorted(times) and len(times) == len(file_order)
    now = [0.0]
    sent = []

    def sleep(dt):
        now[0] += dt

    for m in paced(bag.read_messages(run), rate=2.0, clock=lambda: now[0], sleep=sleep):
        sent.append((now[0], m.log_time_ns))
    due = np.array([(t - sent[0][1]) / 1e9 / 2.0 for _, t in sent])
    np.testing.assert_allclose([s for s, _ in sent], due, atol=1e-9)   # each at its time, none late
