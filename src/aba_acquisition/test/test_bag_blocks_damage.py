"""The ABA chunk layout (`bag.block_index`) against damage no other test has: a file cut at every
record boundary (and inside every record), a byte flipped across the whole file, and the writer's
options (compression, tiny and huge ABA chunks, a bag with no ABA or with only ABA) read by our
reader in both modes and by the independent readers."""
import io
import struct
import warnings

import pytest
from mcap.data_stream import ReadDataStream
from mcap.opcode import Opcode
from mcap.reader import breakup_chunk, make_reader
from mcap.records import Chunk, Message
from rosbags.highlevel import AnyReader

from aba_acquisition import bag
from aba_acquisition.bag import CorruptBagWarning
from aba_acquisition.bag.block_index import ChunkDecodeError, DeferredBlock
from aba_acquisition.msg_conv import block_to_msg
from test_bag import BLOCK_NS, T0, make_block, tacho
from test_bag_blocks import independent

N_BLOCKS = 9


def _write(path, n_blocks=N_BLOCKS, aba=True, small=True, **kwargs):
    span = 3 * (len(bag.encode('aba_msgs/msg/AbaBlock', block_to_msg(make_block(0)))) + 31)
    kwargs.setdefault('chunk_size', span)
    kwargs.setdefault('block_chunk_size', span)
    with bag.BagWriter(path, bag.run_metadata(coach='c', run_id='r'), **kwargs) as writer:
        for i in range(n_blocks):
            t = T0 + i * BLOCK_NS
            if aba:
                writer.write('aba/raw', 'aba_msgs/msg/AbaBlock', block_to_msg(make_block(i)), t)
            if small:
                writer.write('tacho', 'aba_msgs/msg/Tacho', tacho(i), t + 1)
    return path


@pytest.fixture(scope='module', params=['zstd', 'none'])
def run(tmp_path_factory, request):
    """The test bag, its ABA chunks compressed or not (an uncompressed one is read in place)."""
    return _write(tmp_path_factory.mktemp('damage') / 'run.mcap', block_compression=request.param)


def _records(data: bytes):
    """(offset, end, opcode) of every top-level record after the magic."""
    out, pos = [], 8
    while pos + 9 <= len(data):
        opcode, length = struct.unpack_from('<BQ', data, pos)
        out.append((pos, pos + 9 + length, opcode))
        pos += 9 + length
    return out


def _read(path, deferred):
    """(topic, log time, bytes) of every message whose bytes can be read, the damage reported, the
    warnings' categories."""
    damage = []
    got = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter('always')
        for m in bag.read_messages(path, damage=damage, deferred=deferred):
            try:
                got.append((m.topic, m.log_time_ns, bytes(m.cdr.cdr() if isinstance(m.cdr, DeferredBlock) else m.cdr)))
            except ChunkDecodeError:    # a damaged deferred chunk, found when read: its blocks lost (counted)
                pass
    return got, damage, {w.category for w in caught}


def _chunks(data: bytes, path):
    """(end offset, {(topic, log time)}) of every chunk record of an intact file, from its records."""
    with open(path, 'rb') as f:
        topics = {c.id: c.topic for c in make_reader(f).get_summary().channels.values()}
    out = []
    for pos, end, opcode in _records(data):
        if opcode == Opcode.CHUNK:
            chunk = Chunk.read(ReadDataStream(io.BytesIO(data[pos + 9:end])))
            out.append((end, {(topics[r.channel_id], r.log_time) for r in breakup_chunk(chunk)
                              if isinstance(r, Message)}))
    return out


@pytest.mark.parametrize('deferred', [False, True])
def test_a_file_cut_anywhere_loses_only_the_chunks_it_cuts(run, tmp_path, deferred):
    """Cut at every record boundary, one byte after it, one before its end and in its middle: no
    crash, messages in log-time order, each one intact, every message of a chunk that ends before
    the cut read, and the cut reported whenever something was lost."""
    data = run.read_bytes()
    full, _, _ = _read(run, False)
    by_key = {(t, lt): b for t, lt, b in full}
    chunks = _chunks(data, run)
    records = _records(data)
    cuts = sorted({c for pos, end, _ in records for c in (pos, pos + 1, (pos + end) // 2, end - 1)})
    cut = tmp_path / 'cut.mcap'
    for at in cuts:
        cut.write_bytes(data[:at])
        got, damage, categories = _read(cut, deferred)
        times = [lt for _, lt, _ in got]
        assert times == sorted(times), at
        assert all(by_key[(t, lt)] == b for t, lt, b in got), at          # nothing garbled
        keys = {(t, lt) for t, lt, _ in got}
        assert len(keys) == len(got), at                                  # nothing twice
        expected = set().union(*(m for end, m in chunks if end <= at))
        assert expected <= keys, (at, len(expected - keys))
        if len(got) < len(full):
            assert damage and damage[0].truncated_at is not None, at
            assert bag.TruncatedBagWarning in categories, at


@pytest.mark.parametrize('deferred', [False, True])
def test_a_byte_flipped_anywhere_garbles_nothing_and_what_is_lost_is_reported(run, tmp_path, deferred):
    """One byte flipped at every record's header, in the middle of every record and every 1,999
    bytes: no crash, nothing garbled or read twice, log-time order, and any message lost reported
    (a warning and a `FileDamage` counting at least as many messages as were lost)."""
    data = run.read_bytes()
    full, _, _ = _read(run, False)
    by_key = {(t, lt): b for t, lt, b in full}
    records = _records(data)
    flips = sorted({c for pos, end, _ in records for c in (pos, pos + 1, pos + 9, (pos + end) // 2, end - 1)}
                   | set(range(8, len(data), 1999)))
    bad = tmp_path / 'flip.mcap'
    for at in flips:
        damaged = bytearray(data)
        damaged[at] ^= 0x5A
        bad.write_bytes(bytes(damaged))
        got, damage, categories = _read(bad, deferred)
        times = [lt for _, lt, _ in got]
        assert times == sorted(times), at
        assert all(by_key.get((t, lt)) == b for t, lt, b in got), at
        assert len({(t, lt) for t, lt, _ in got}) == len(got), at
        if len(got) < len(full):
            assert damage and damage[0].damaged, at
            assert categories & {bag.CorruptBagWarning, bag.TruncatedBagWarning}, at
            d = damage[0]
            if d.truncated_at is None and d.messages_known:
                assert d.messages >= len(full) - len(got), (at, d.messages, len(full) - len(got))


@pytest.mark.parametrize('compression', ['none', 'lz4', 'zstd'])
@pytest.mark.parametrize('block_compression', ['none', 'lz4', 'zstd'])
@pytest.mark.parametrize('block_chunk_size', [1, 64 << 20])
@pytest.mark.parametrize('topics', ['both', 'aba only', 'no aba'])
def test_every_writer_option_reads_the_same_in_every_reader(tmp_path, compression, block_compression,
                                                            block_chunk_size, topics):
    path = _write(tmp_path / 'run.mcap', n_blocks=5, aba=topics != 'no aba', small=topics != 'aba only',
                  compression=compression, block_chunk_size=block_chunk_size, block_compression=block_compression)
    with warnings.catch_warnings():
        warnings.simplefilter('error')          # an intact bag: not one warning
        eager, _, _ = _read(path, False)
        lazy, _, _ = _read(path, True)
    assert lazy == eager
    assert [lt for _, lt, _ in eager] == sorted(lt for _, lt, _ in eager)
    theirs, rosbags = independent(path)
    assert sorted(eager) == theirs == rosbags
    assert len(eager) == 5 * ((topics != 'no aba') + (topics != 'aba only'))
    with open(path, 'rb') as f:       # each kind of chunk compressed as asked (MCAP names it per chunk)
        summary = make_reader(f).get_summary()
    aba_id = {c.topic: c.id for c in summary.channels.values()}.get('/aba/raw')
    names = {'none': '', 'lz4': 'lz4', 'zstd': 'zstd'}
    expected = {(True, names[block_compression])} if topics != 'no aba' else set()
    if topics != 'aba only':
        expected.add((False, names[compression]))
    assert {(set(c.message_index_offsets) == {aba_id}, c.compression) for c in summary.chunk_indexes} == expected


@pytest.mark.parametrize('field', ['sequence', 'first_sample_index', 'samples_per_channel', 'stamp_ns'])
def test_an_index_that_disagrees_with_its_chunk_is_an_error_not_misplaced_samples(tmp_path, monkeypatch, field):
    """A writer bug that indexes a block with a header its message does not carry: the eager
    reader (which never uses the index) reads the bag as it is; the deferred reader, which places
    the samples by the index header, raises `ChunkDecodeError` when the chunk is decompressed
    instead of handing out samples under the wrong sequence or sample index."""
    from aba_acquisition.bag import writer as writer_module
    from aba_acquisition.bag.block_index import block_header

    def wrong(cdr, log_time_ns):
        h = block_header(cdr, log_time_ns)
        return h._replace(**{field: getattr(h, field) + 1}) if h.sequence == 4 else h

    monkeypatch.setattr(writer_module, 'block_header', wrong)
    path = _write(tmp_path / 'run.mcap')
    monkeypatch.undo()
    eager, _, _ = _read(path, False)
    assert eager == sorted(independent(path)[0], key=lambda m: m[1])
    lazy = [m for m in bag.read_messages(path, deferred=True) if isinstance(m.cdr, DeferredBlock)]
    assert len(lazy) == N_BLOCKS
    with pytest.warns(CorruptBagWarning, match='count as missing samples') as warned:
        for m in lazy:
            if (m.log_time_ns - T0) // BLOCK_NS in (3, 4, 5):
                with pytest.raises(ChunkDecodeError):      # the chunk of blocks 3-5, on every access
                    m.cdr.cdr()
            else:
                assert bytes(m.cdr.cdr()) == next(b for t, lt, b in eager if lt == m.log_time_ns)
    assert len(warned) == 1                                 # warned once, for its one chunk


def test_a_split_run_with_a_sequence_reset_and_a_channel_set_change_reads_the_same_everywhere(tmp_path):
    """A directory bag split by duration, its ABA restarting (sequence and sample index back to 0)
    and going from 8 to 4 channels: the deferred headers are the blocks' own, and mcap and
    rosbags read the same messages as both of our modes."""
    from aba_acquisition.bag.block_index import block_header
    from aba_acquisition.channels import Block
    path = tmp_path / 'run'
    with bag.BagWriter(path, bag.run_metadata(coach='c', run_id='r'), split_duration_s=0.25,
                       block_chunk_size=150_000) as writer:
        for i in range(10):
            b = make_block(i)
            if i >= 5:      # a restart with half the channels
                b = Block(i - 5, (i - 5) * 3200, b.sample_rate_hz, b.stamp_ns, b.channels[:4], b.data[:4])
            t = T0 + i * BLOCK_NS
            writer.write('aba/raw', 'aba_msgs/msg/AbaBlock', block_to_msg(b), t)
            writer.write('tacho', 'aba_msgs/msg/Tacho', tacho(i), t + 1)
    files = bag.bag_files(path)
    assert len(files) > 1
    with warnings.catch_warnings():
        warnings.simplefilter('error')
        eager = list(bag.read_messages(path))
        lazy = list(bag.read_messages(path, deferred=True))
    assert [(m.topic, m.log_time_ns) for m in lazy] == [(m.topic, m.log_time_ns) for m in eager]
    deferred = [m for m in lazy if isinstance(m.cdr, DeferredBlock)]
    assert len(deferred) >= 5
    by_time = {m.log_time_ns: m.cdr for m in eager}
    for m in deferred:
        assert m.cdr.header == block_header(by_time[m.log_time_ns], m.log_time_ns)
        assert bytes(m.cdr.cdr()) == bytes(by_time[m.log_time_ns])
    ours = sorted((m.topic, m.log_time_ns, bytes(m.cdr)) for m in eager)
    mcap_all = sorted(x for f in files for x in independent(f)[0])
    with AnyReader([path], default_typestore=bag.typestore()) as r:
        rosbags = sorted((c.topic, t, bytes(raw)) for c, t, raw in r.messages())
    assert ours == mcap_all == rosbags and len(ours) == 20
