"""aba_acquisition.bag: bags read back by two independent libraries, truncation, splits, filters."""
import os
import signal
import subprocess
import sys
import textwrap
import warnings

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader

from aba_acquisition import bag
from aba_acquisition.channels import Block, ChannelInfo
from aba_acquisition.msg_conv import block_from_msg, block_to_msg

CHANNELS = tuple(ChannelInfo(name=f'a{i // 2 + 1}_{"left" if i % 2 == 0 else "right"}_z', axle=i // 2 + 1,
                             side='left' if i % 2 == 0 else 'right') for i in range(8))
T0 = 1_700_000_000_000_000_000
BLOCK_NS = 125_000_000   # 3200 samples at 25.6 kHz


def make_block(i: int) -> Block:
    rng = np.random.default_rng(i)
    return Block(i, i * 3200, 25600.0, T0 + i * BLOCK_NS, CHANNELS,
                 rng.normal(0.0, 20.0, (8, 3200)).astype(np.float32))   # 25,600 floats


def tacho(i: int):
    types = bag.typestore().types
    header = types['std_msgs/msg/Header'](stamp=types['builtin_interfaces/msg/Time'](sec=1_700_000_000 + i,
                                                                                       nanosec=7), frame_id='tacho')
    return bag.message_class('aba_msgs/Tacho')(header=header, pulses=10 * i, distance_m=0.5 * i, speed_mps=20.0,
                                               direction=1, pulses_per_revolution=100, wheel_diameter_m=0.92)


def write_run(path, n_blocks=12, **kwargs):
    """AbaBlock from rclpy messages, Tacho from rosbags objects, NavSatFix as CDR bytes."""
    from sensor_msgs.msg import NavSatFix
    from rclpy.serialization import serialize_message
    meta = bag.run_metadata(coach='coach-7', run_id='test-run', parameters={'rate_hz': 25600.0})
    with bag.BagWriter(path, meta, **kwargs) as writer:
        for i in range(n_blocks):
            t = T0 + i * BLOCK_NS
            writer.write('aba/raw', 'aba_msgs/msg/AbaBlock', block_to_msg(make_block(i)), t)
            writer.write('tacho', 'aba_msgs/msg/Tacho', tacho(i), t + 1)
            fix = NavSatFix(latitude=52.0 + i * 1e-5, longitude=4.3)
            writer.write_cdr('/gps/fix', 'sensor_msgs/msg/NavSatFix', serialize_message(fix), t + 2)
    return writer


def test_rosbags_and_mcap_ros2_decode_every_message(tmp_path):
    path = tmp_path / 'run'
    writer = write_run(path)
    assert writer.message_count == 36
    # independent reader 1: rosbags, through the rosbag2 directory and metadata.yaml
    seen = {'/aba/raw': 0, '/tacho': 0, '/gps/fix': 0}
    with AnyReader([path], default_typestore=bag.typestore()) as reader:
        assert reader.message_count == 36
        for connection, _, raw in reader.messages():
            msg = reader.deserialize(raw, connection.msgtype)
            seen[connection.topic] += 1
            if connection.topic == '/aba/raw':
                block = block_from_msg(msg)
                np.testing.assert_array_equal(block.data, make_block(block.sequence).data)
                assert len(msg.data) == 25600 and msg.channels[3].name == CHANNELS[3].name
            elif connection.topic == '/tacho':
                assert msg.wheel_diameter_m == 0.92
    assert seen == {'/aba/raw': 12, '/tacho': 12, '/gps/fix': 12}
    # independent reader 2: mcap-ros2-support decodes from the schema text in the file alone
    seen = {'/aba/raw': 0, '/tacho': 0, '/gps/fix': 0}
    for file in bag.bag_files(path):
        with open(file, 'rb') as stream:
            reader = make_reader(stream, decoder_factories=[DecoderFactory()])
            for schema, channel, _, msg in reader.iter_decoded_messages():
                seen[channel.topic] += 1
                assert schema.encoding == 'ros2msg' and channel.message_encoding == 'cdr'
                if channel.topic == '/aba/raw':
                    np.testing.assert_array_equal(np.asarray(msg.data, np.float32),
                                                  make_block(msg.sequence).data.ravel())
                    assert msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec == T0 + msg.sequence * BLOCK_NS
                elif channel.topic == '/gps/fix':
                    assert msg.longitude == 4.3
    assert seen == {'/aba/raw': 12, '/tacho': 12, '/gps/fix': 12}


def test_file_format_profile_schema_compression_and_run_metadata(tmp_path):
    write_run(tmp_path / 'one.mcap', n_blocks=3, compression='lz4')
    with open(tmp_path / 'one.mcap', 'rb') as f:
        reader = make_reader(f)
        assert reader.get_header().profile == 'ros2'
        summary = reader.get_summary()
        schema = next(s for s in summary.schemas.values() if s.name == 'aba_msgs/msg/AbaBlock')
        text = schema.data.decode()
        assert 'MSG: std_msgs/Header' in text and 'MSG: builtin_interfaces/Time' in text
        assert 'MSG: aba_msgs/AbaChannel' in text and 'float32[] data' in text
        assert {c.compression for c in summary.chunk_indexes} == {'lz4'}
        channel = next(c for c in summary.channels.values() if c.topic == '/aba/raw')
        assert 'reliability: reliable' in channel.metadata['offered_qos_profiles']
        assert channel.metadata['topic_type_hash'].startswith('RIHS01_')
        run = {m.name: m.metadata for m in reader.iter_metadata()}['aba_run']
    assert run['coach'] == 'coach-7' and run['run_id'] == 'test-run'
    assert run['software_version'] and run['date'].startswith('20')
    assert '"rate_hz": 25600.0' in run['parameters']


@pytest.mark.parametrize('chunk_size', [1 << 20, 150_000])   # one chunk; chunks skipped by time
def test_decode_gives_numpy_arrays_and_filters_by_topic_and_time(tmp_path, chunk_size):
    write_run(tmp_path / 'run', chunk_size=chunk_size)
    msgs = list(bag.read_messages(tmp_path / 'run', topics=['aba/raw'], start_ns=T0 + 3 * BLOCK_NS,
                                  end_ns=T0 + 5 * BLOCK_NS))
    assert [bag.decode(m.msgtype, m.cdr).sequence for m in msgs] == [3, 4, 5]
    data = bag.decode(msgs[0].msgtype, msgs[0].cdr).data
    assert isinstance(data, np.ndarray) and data.dtype == np.float32 and data.size == 25600
    info = bag.bag_info(tmp_path / 'run')
    assert info.message_count == 36 and info.topics['/tacho'].count == 12
    assert info.topics['/aba/raw'].msgtype == 'aba_msgs/msg/AbaBlock'
    assert info.truncated_files == [] and info.metadata['aba_run']['coach'] == 'coach-7'


def test_an_interrupt_while_reading_reaches_the_caller_as_itself(tmp_path, monkeypatch):
    """Ctrl-C inside a chunk's decompression: the caller gets its KeyboardInterrupt, not a
    BufferError from closing the memory map while the traceback still holds a view into it."""
    from aba_acquisition.bag import chunks
    write_run(tmp_path / 'run', chunk_size=150_000)
    with open(tmp_path / 'run' / 'run_0.mcap', 'rb') as f:
        n_chunks = len(make_reader(f).get_summary().chunk_indexes)
    calls = []

    def interrupted(packed, size):
        calls.append(len(packed))
        if len(calls) == n_chunks:
            raise KeyboardInterrupt
        return chunks._zstd(packed, size)

    monkeypatch.setitem(chunks._DECOMPRESS, 'zstd', interrupted)
    got = []
    with pytest.raises(KeyboardInterrupt):
        for m in bag.read_messages(tmp_path / 'run'):
            got.append(m)
    assert len(calls) == n_chunks and got     # the chunks before were read, the last one interrupted


@pytest.mark.parametrize('fraction', [0.0005, 0.13, 0.5, 0.77, 0.97])
def test_truncated_file_reads_up_to_last_complete_chunk_with_warning(tmp_path, fraction):
    full = tmp_path / 'full.mcap'
    write_run(full, chunk_size=150_000)
    reference = list(bag.read_messages(full))
    data = full.read_bytes()
    cut = tmp_path / 'cut.mcap'
    cut.write_bytes(data[:max(9, int(len(data) * fraction))])
    with pytest.warns(bag.TruncatedBagWarning, match='truncated'):
        got = list(bag.read_messages(cut))
    kept = set(got)
    assert len(kept) == len(got) and got == [m for m in reference if m in kept]   # same order, nothing garbled
    for topic in {m.topic for m in reference}:      # what is lost is the end of every topic
        of_topic = [m for m in reference if m.topic == topic]
        assert [m for m in got if m.topic == topic] == of_topic[:sum(m.topic == topic for m in got)]
    if fraction >= 0.5:
        assert len(got) >= 0.3 * len(reference)
    for m in got:
        bag.decode(m.msgtype, m.cdr)
    # repair: the complete part becomes a file any reader opens
    repaired = bag.repair(cut, tmp_path / 'repaired.mcap')
    assert repaired.message_count == len(got) and repaired.truncated_files == []
    if got:
        with AnyReader([tmp_path / 'repaired.mcap'], default_typestore=bag.typestore()) as reader:
            assert sum(1 for _ in reader.messages()) == len(got)


def test_split_by_size_and_duration_and_directory_without_metadata(tmp_path):
    by_size = write_run(tmp_path / 'size', chunk_size=100_000, split_size_bytes=300_000)
    assert len(by_size.files) >= 3
    for f in by_size.files:   # every split is a complete MCAP file of its own
        with open(f, 'rb') as stream:
            assert make_reader(stream).get_summary().statistics.message_count > 0
    by_time = write_run(tmp_path / 'time', split_duration_s=0.5)
    assert len(by_time.files) == 3   # 12 blocks of 0.125 s: 4 blocks (0.375..0.5 s) per file
    (tmp_path / 'time' / 'metadata.yaml').unlink()   # as after a killed recording
    times = [m.log_time_ns for m in bag.read_messages(tmp_path / 'time')]
    assert len(times) == 36 and times == sorted(times)
    listed = [m.log_time_ns for m in bag.read_messages([str(f) for f in by_time.files])]
    assert listed == times


def test_writer_refuses_bad_arguments(tmp_path):
    with pytest.raises(ValueError, match='compression'):
        bag.BagWriter(tmp_path / 'a', compression='gzip')
    with pytest.raises(ValueError, match='split'):
        bag.BagWriter(tmp_path / 'a.mcap', split_size_bytes=10)
    with bag.BagWriter(tmp_path / 'b') as writer:
        writer.write('tacho', 'aba_msgs/msg/Tacho', tacho(0), T0)
        with pytest.raises(ValueError, match='type'):
            writer.write_cdr('tacho', 'sensor_msgs/msg/NavSatFix', b'\0\1\0\0', T0)
    with pytest.raises(FileExistsError):
        bag.BagWriter(tmp_path / 'b')
    with bag.BagWriter(tmp_path / 'c') as writer, pytest.raises(ValueError, match='nope_msgs/msg/Nothing'):
        writer.add_topic('x', 'nope_msgs/msg/Nothing')


def test_writer_process_killed_with_sigkill_leaves_readable_file(tmp_path):
    """The unbuffered chunk writes survive SIGKILL: readable up to the last flushed chunk."""
    script = textwrap.dedent(f"""
        import sys, time
        from aba_acquisition import bag
        w = bag.BagWriter({str(tmp_path / 'killed')!r}, chunk_size=4096, flush_interval_s=0.05)
        i = 0
        while True:
            w.write_cdr('/x', 'std_msgs/msg/UInt32', bytes([0, 1, 0, 0]) + i.to_bytes(4, 'little'), {T0} + i)
            i += 1
            if i == 2000:
                print('ready', flush=True)
            time.sleep(0.0002)
    """)
    proc = subprocess.Popen([sys.executable, '-c', script], stdout=subprocess.PIPE, text=True)
    try:
        assert proc.stdout.readline().strip() == 'ready'
    finally:
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(10)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter('always')
        values = [bag.decode(m.msgtype, m.cdr).data for m in bag.read_messages(tmp_path / 'killed')]
    assert any(issubclass(w.category, bag.TruncatedBagWarning) for w in caught)
    assert len(values) >= 1500 and values == list(range(len(values)))


def test_background_writer_counts_what_it_cannot_queue(tmp_path):
    writer = bag.BagWriter(tmp_path / 'bg', chunk_size=1 << 16)
    background = bag.BackgroundWriter(writer, max_queue_bytes=300_000, min_free_bytes=0)
    with pytest.raises(ValueError, match='nope_msgs'):
        background.declare('/y', 'nope_msgs/msg/Nothing')
    cdr = bag.encode('aba_msgs/msg/AbaBlock', block_to_msg(make_block(0)))   # ~100 kB
    assert not background.submit('/aba/raw', 'aba_msgs/msg/AbaBlock', cdr * 4, T0)   # larger than the queue
    accepted = sum(background.submit('/aba/raw', 'aba_msgs/msg/AbaBlock', cdr, T0 + i) for i in range(200))
    background.close()
    stats = background.stats()
    assert stats['written'] == accepted and stats['dropped'] == 201 - accepted and stats['state'] == 'closed'
    assert bag.bag_info(tmp_path / 'bg').message_count == accepted
