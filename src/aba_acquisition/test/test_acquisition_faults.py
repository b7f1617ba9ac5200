"""Fault injection on aba_acquisition: damaged bags, bad bag folders, a full disk, impossible fixes.

Each test reproduces one fault of issue 20 and asserts the outcome: the intact part kept, a
counted or one-line report, a non-zero exit code where the run failed.
"""
import io
import math
import subprocess
import sys
import warnings

import numpy as np
import pytest
from mcap.reader import make_reader

from aba_acquisition import bag, nmea
from aba_acquisition.bag.chunks import RawMessage, chunk_records
from test_bag import T0, tacho, write_run

GARBAGE_BYTES = 4096


# ----------------------------------------------------------------------------- corrupt chunks

def small_chunk_bag(path, n=1500, chunk_size=4096):
    """A complete single-file bag of many small chunks (a 4 KB hit spans several chunks)."""
    with bag.BagWriter(path, bag.run_metadata(run_id='faults'), chunk_size=chunk_size) as writer:
        for i in range(n):
            writer.write('tacho', 'aba_msgs/msg/Tacho', tacho(i), T0 + i * 1_000_000)
    return path


def chunks_of(path):
    """(chunk index, its messages as (log_time, data)) of an intact file, in file order."""
    data = path.read_bytes()
    with open(path, 'rb') as f:
        indexes = sorted(make_reader(f).get_summary().chunk_indexes, key=lambda c: c.chunk_start_offset)
    out = []
    for c in indexes:
        body = data[c.chunk_start_offset + 9:c.chunk_start_offset + c.chunk_length]
        out.append((c, [(r.log_time, r.data) for r in chunk_records(body) if hasattr(r, 'log_time')]))
    return out


def corrupt(path, out, offset, nbytes=GARBAGE_BYTES, keep_summary=True, seed=0):
    """Copy `path` to `out` with `nbytes` random bytes written at `offset`; without
    `keep_summary` the copy also ends after its last chunk (no summary, no footer)."""
    data = bytearray(path.read_bytes())
    data[offset:offset + nbytes] = np.random.default_rng(seed).integers(0, 256, nbytes, dtype=np.uint8).tobytes()
    if not keep_summary:
        last = chunks_of(path)[-1][0]
        data = data[:last.chunk_start_offset + last.chunk_length]
    out.write_bytes(bytes(data))
    return out


def read_all(path, views=False):
    damage = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter('always')
        got = [(m.log_time_ns, bytes(m.cdr)) for m in bag.read_messages(path, damage=damage, views=views)]
    return got, damage, caught


@pytest.fixture(scope='module')
def clean_bag(tmp_path_factory):
    return small_chunk_bag(tmp_path_factory.mktemp('faults') / 'clean.mcap')


@pytest.mark.parametrize('keep_summary', [True, False], ids=['with-summary', 'no-summary'])
@pytest.mark.parametrize('fraction', [0.05, 0.25, 0.5, 0.75, 0.9])
def test_corrupt_chunks_are_skipped_and_counted(clean_bag, tmp_path, fraction, keep_summary):
    chunks = chunks_of(clean_bag)
    offset = int(chunks[-1][0].chunk_start_offset * fraction)
    hit = [i for i, (c, _) in enumerate(chunks)
           if c.chunk_start_offset < offset + GARBAGE_BYTES and c.chunk_start_offset + c.chunk_length > offset]
    expected = [m for i, (_, msgs) in enumerate(chunks) if i not in hit for m in msgs]
    lost = sum(len(chunks[i][1]) for i in hit)
    assert hit and lost > 0
    got, damage, caught = read_all(corrupt(clean_bag, tmp_path / 'bad.mcap', offset, keep_summary=keep_summary))
    assert got == expected                              # every intact chunk, nothing else
    assert len(damage) == 1 and damage[0].corrupt
    assert damage[0].bytes >= GARBAGE_BYTES - 2 * chunks[0][0].chunk_length
    if keep_summary:        # the summary names every chunk and the message count
        assert damage[0].chunks == len(hit) and damage[0].messages == lost and damage[0].messages_known
        assert damage[0].truncated_at is None
    else:                   # damaged stretches count as one each; the file has no footer either
        assert 1 <= damage[0].chunks <= len(hit)
        assert damage[0].truncated_at == chunks[-1][0].chunk_start_offset + chunks[-1][0].chunk_length
    messages = [str(w.message) for w in caught if issubclass(w.category, bag.CorruptBagWarning)]
    assert len(messages) == 1 and 'damaged chunk' in messages[0]
    assert ('truncated' in messages[0]) != keep_summary


def test_chunk_parser_gives_the_mcap_librarys_records(tmp_path):
    """`chunk_records` (own struct walk over the decompressed chunk) against mcap's
    `breakup_chunk`, on zstd, lz4 and uncompressed chunks (also read in place): the same records,
    field by field."""
    from mcap.data_stream import ReadDataStream
    from mcap.records import Chunk, Message
    from mcap.stream_reader import breakup_chunk
    for compression in ('zstd', 'lz4', 'none'):
        path = tmp_path / f'{compression}.mcap'
        write_run(path, n_blocks=6, chunk_size=20_000, compression=compression)
        data = path.read_bytes()
        with open(path, 'rb') as f:
            indexes = make_reader(f).get_summary().chunk_indexes
        assert len(indexes) >= 3
        for c in indexes:
            body = data[c.chunk_start_offset + 9:c.chunk_start_offset + c.chunk_length]
            want = breakup_chunk(Chunk.read(ReadDataStream(io.BytesIO(body))), validate_crc=True)
            for views, in_place in ((False, False), (True, False), (True, True)):
                got = chunk_records(body, views, in_place)
                assert [type(r) for r in got] == [RawMessage if type(r) is Message else type(r) for r in want]
                assert [{k: bytes(v) if isinstance(v, memoryview) else v
                         for k, v in (r._asdict() if isinstance(r, RawMessage) else vars(r)).items()}
                        for r in got] == [vars(r) for r in want]
            bad = bytearray(body)
            bad[-100] ^= 0xFF                   # one flipped bit pattern in the records: CRC (or zstd) fails
            assert chunk_records(bytes(bad)) is None


def test_views_read_the_same_bytes_from_a_damaged_bag(clean_bag, tmp_path):
    """read_messages(views=True) (memoryviews into the chunks) = the copies, damage reported alike."""
    bad = corrupt(clean_bag, tmp_path / 'bad.mcap', clean_bag.stat().st_size // 3)
    copies, damage, _ = read_all(bad)
    views, damage_v, _ = read_all(bad, views=True)
    assert views == copies and len(copies) > 0
    assert [d.describe() for d in damage_v] == [d.describe() for d in damage] and damage[0].corrupt


def test_one_corrupt_chunk_in_a_bag_of_big_chunks(tmp_path):
    """The issue's case: 4 KB of random bytes a quarter into a complete bag of ~1 MB chunks."""
    path = tmp_path / 'run.mcap'
    write_run(path, n_blocks=40, chunk_size=300_000)
    chunks = chunks_of(path)
    size = path.stat().st_size
    hit = [i for i, (c, _) in enumerate(chunks)
           if c.chunk_start_offset < size // 4 + GARBAGE_BYTES and c.chunk_start_offset + c.chunk_length > size // 4]
    assert len(hit) == 1 and len(chunks) >= 6
    got, damage, _ = read_all(corrupt(path, tmp_path / 'bad.mcap', size // 4))
    assert len(got) == 120 - len(chunks[hit[0]][1])
    assert (damage[0].chunks, damage[0].messages) == (1, len(chunks[hit[0]][1]))


def run_bag_cli(*args):
    return subprocess.run([sys.executable, '-m', 'aba_acquisition.bag', *map(str, args)],
                          capture_output=True, text=True, timeout=120)


def test_repair_keeps_intact_chunks_and_says_what_it_skipped(clean_bag, tmp_path):
    chunks = chunks_of(clean_bag)
    bad = corrupt(clean_bag, tmp_path / 'bad.mcap', chunks[len(chunks) // 4][0].chunk_start_offset + 100)
    intact, _, _ = read_all(bad)
    proc = run_bag_cli('repair', bad, tmp_path / 'fixed')
    assert proc.returncode == 1, proc.stderr            # done, but with losses
    assert 'warning:' in proc.stderr and 'damaged chunk(s) skipped' in proc.stderr
    assert 'Traceback' not in proc.stderr
    fixed, damage, caught = read_all(tmp_path / 'fixed')
    assert fixed == intact and not damage and not caught
    info = bag.bag_info(tmp_path / 'fixed')
    assert info.message_count == len(intact)
    assert int(info.metadata[bag.REPAIR_METADATA_NAME]['messages_skipped']) == 1500 - len(intact)
    verify = run_bag_cli('info', '--verify', bad)
    assert verify.returncode == 1 and 'DAMAGED' in verify.stdout


# ----------------------------------------------------------------------------- bad bag folders

@pytest.mark.parametrize('text', ['{{{ not yaml', 'just a string', 'rosbag2_bagfile_information: 3',
                                  '\x00\x01\x02garbage'])
def test_garbage_metadata_yaml_is_a_one_line_error(tmp_path, text):
    folder = tmp_path / 'run'
    write_run(folder, n_blocks=2)
    (folder / 'metadata.yaml').write_text(text)
    with pytest.raises(ValueError, match='metadata.yaml'):
        bag.bag_files(folder)
    proc = run_bag_cli('info', folder)
    assert proc.returncode == 2 and 'Traceback' not in proc.stderr
    assert proc.stderr.strip().count('\n') == 0 and 'metadata.yaml' in proc.stderr


def test_garbage_metadata_yaml_in_aba_play(tmp_path):
    folder = tmp_path / 'run'
    write_run(folder, n_blocks=2)
    (folder / 'metadata.yaml').write_text('{{{ not yaml')
    proc = subprocess.run(['aba-play', str(folder), '--fast'], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and 'Traceback' not in proc.stderr and 'metadata.yaml' in proc.stderr


def test_metadata_naming_a_missing_file_reads_the_mcap_that_is_there(tmp_path):
    folder = tmp_path / 'run'
    write_run(folder, n_blocks=3)
    (folder / 'run_0.mcap').rename(folder / 'renamed.mcap')
    with pytest.warns(bag.MissingBagFileWarning, match='run_0.mcap'):
        files = bag.bag_files(folder)
    assert files == [folder / 'renamed.mcap']
    with warnings.catch_warnings():
        warnings.simplefilter('ignore', bag.MissingBagFileWarning)
        assert len(list(bag.read_messages(folder))) == 9
    (folder / 'renamed.mcap').unlink()
    with pytest.raises(FileNotFoundError, match='names run_0.mcap'):
        bag.bag_files(folder)


# ----------------------------------------------------------------------------- a full disk

@pytest.fixture
def small_disk(tmp_path):
    """A 2 MB file system for the recorder: a tmpfs (root), else a file size limit for the
    recorder process (RLIMIT_FSIZE), which fails its writes the same way (an OSError)."""
    disk = tmp_path / 'disk'
    disk.mkdir()
    mounted = subprocess.run(['mount', '-t', 'tmpfs', '-o', 'size=2m', 'tmpfs', str(disk)],
                             capture_output=True).returncode == 0
    yield disk, (None if mounted else _file_size_limit(2 << 20))
    if mounted:
        subprocess.run(['umount', str(disk)], check=True)


def _file_size_limit(nbytes):
    def limit():
        import resource
        import signal
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)   # an EFBIG error instead of the signal
        resource.setrlimit(resource.RLIMIT_FSIZE, (nbytes, nbytes))
    return limit


def test_full_disk_ends_the_recording_with_an_error_and_keeps_what_is_on_disk(small_disk):
    from aba_acquisition.msg_conv import block_to_msg
    from test_bag import make_block
    from test_record import Ros, publishers
    disk, preexec = small_disk
    out = disk / 'run'
    proc = subprocess.Popen(['aba-record', '-o', str(out), '--topics', 'aba/raw', '--chunk-size-kb', '64',
                             '--min-free-disk-mb', '0'], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, preexec_fn=preexec)
    ros = Ros()
    try:
        pub = publishers(ros)['aba/raw']
        assert ros.spin_until(lambda: pub.get_subscription_count() >= 1, 60)
        sent = 0
        while proc.poll() is None and sent < 200:    # 200 blocks of ~100 kB do not fit in 2 MB
            pub.publish(block_to_msg(make_block(sent)))
            sent += 1
            ros.spin_until(lambda: proc.poll() is not None, 0.05)
        ros.spin_until(lambda: proc.poll() is not None, 60)
    finally:
        ros.close()
        if proc.poll() is None:
            proc.kill()
        log, _ = proc.communicate(timeout=60)
    assert proc.returncode == 1, log
    errors = [line for line in log.splitlines() if line.startswith('aba-record: error:')]
    assert len(errors) == 1 and ('No space left' in errors[0] or 'too large' in errors[0]), log
    closed = [line for line in log.splitlines() if line.startswith('aba-record: closed')]
    assert len(closed) == 1, log
    written = int(closed[0].split(': ')[2].split(' messages written')[0])
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter('always')
        sequences = [bag.decode(m.msgtype, m.cdr).sequence for m in bag.read_messages(out)]
    assert 5 < written == len(sequences) < sent           # the counter is what the file holds
    assert sequences == list(range(written))              # nothing lost before the failure
    assert [w.category for w in caught] == [bag.TruncatedBagWarning]    # cut back: no damaged chunk
    meta = bag.read_metadata_yaml(out / 'metadata.yaml')
    assert meta['message_count'] == written and 'write failed' in meta['custom_data']['recording_error']
    assert not (out / '.reserve').exists()


# ----------------------------------------------------------------------------- impossible fixes

IMPOSSIBLE_GGA = nmea.with_checksum('GPGGA,120000.00,9512.0000,N,20006.6000,E,1,08,-5.0,50.0,M,0.0,M,,')


def gga(lat='5200.0000', ns='N', lon='00418.0000', ew='E', hdop='0.9', alt='50.0'):
    return nmea.with_checksum(f'GPGGA,120000.00,{lat},{ns},{lon},{ew},1,08,{hdop},{alt},M,0.0,M,,')


@pytest.mark.parametrize('sentence,reason', [
    (IMPOSSIBLE_GGA, 'latitude'),                       # the case: 95.2 deg, 200.11 deg, HDOP -5
    (gga(lon='20006.6000'), 'longitude'),
    (gga(hdop='-5.0'), 'hdop'),
    (gga(hdop='0.0'), 'hdop'),
    (gga(alt='99999.0'), 'altitude'),
    (gga(alt='-5000.0'), 'altitude'),
])
def test_impossible_gga_is_no_fix_and_counted_by_reason(sentence, reason):
    d = nmea.NmeaDecoder()
    (fix,) = d.feed((sentence + '\r\n').encode())
    assert fix.status == nmea.STATUS_NO_FIX and fix.invalid == reason
    assert math.isnan(fix.latitude_deg) and math.isnan(fix.longitude_deg)
    assert d.stats.invalid == {reason: 1} and d.stats.as_dict()[f'invalid_{reason}'] == 1
    (good,) = d.feed((gga() + '\r\n').encode())         # the next sane fix goes out as before
    assert good.status == nmea.STATUS_FIX and good.latitude_deg == pytest.approx(52.0) and not good.invalid


def test_impossible_rmc_fix_speed_course_and_gst():
    d = nmea.NmeaDecoder()
    rmc = nmea.with_checksum('GPRMC,120000.00,A,9512.0000,N,00418.0000,E,9999.0,400.0,020126,,,A')
    events = d.feed(((rmc + '\r\n') * 2).encode())      # two RMC without GGA: RMC gives the fix
    fixes = [e for e in events if isinstance(e, nmea.GpsFix)]
    assert [f.status for f in fixes] == [nmea.STATUS_NO_FIX] and fixes[0].invalid == 'latitude'
    assert not [e for e in events if isinstance(e, nmea.GpsVelocity)]     # 9999 kn = 5.1 km/s
    vtg = nmea.with_checksum('GPVTG,400.0,T,,M,10.0,N,18.52,K,A')
    (vel,) = d.feed((vtg + '\r\n').encode())
    assert vel.speed_mps == pytest.approx(5.144, abs=1e-3) and math.isnan(vel.course_deg)
    d.feed((nmea.with_checksum('GPGST,120000.00,1.0,,,,-1.0,1.0,2.0') + '\r\n').encode())
    assert d.stats.invalid == {'latitude': 1, 'speed': 2, 'course': 1, 'gst': 1}


def test_too_long_counts_lines_not_reads():
    d = nmea.NmeaDecoder()
    line = b'$' + b'X' * (2 << 20) + b'\n'
    for i in range(0, len(line), 2048):                # a 2 MB line in 2 kB reads
        d.feed(line[i:i + 2048])
    events = d.feed((gga() + '\r\n').encode())
    assert d.stats.too_long == 1 and d.stats.lines == 2 and len(events) == 1


def test_gps_node_does_not_publish_an_impossible_fix_as_fix():
    from diagnostic_msgs.msg import DiagnosticArray
    from sensor_msgs.msg import NavSatFix
    from acq_ros import Collector, start_node, stop_node
    from test_gps_node import Pty, diag_values
    p = Pty()
    col = Collector({'/gps/fix': NavSatFix, '/diagnostics': DiagnosticArray})
    proc = start_node('gps_node', {'port': p.path})
    try:
        assert col.wait_for(lambda: (diag_values(col, p.path, 'serial') or {}).get('open') == 'True', 30.0, proc)
        p.write_paced((IMPOSSIBLE_GGA + '\r\n' + gga() + '\r\n').encode())
        fixes = col.wait_count('/gps/fix', 2, 30.0, proc)
        assert [f.status.status for f in fixes] == [NavSatFix().status.STATUS_NO_FIX, NavSatFix().status.STATUS_FIX]
        assert math.isnan(fixes[0].latitude) and fixes[1].latitude == pytest.approx(52.0)
        assert col.wait_for(lambda: (diag_values(col, p.path, 'nmea') or {}).get('invalid_latitude') == '1', 30.0)
        values = diag_values(col, p.path, 'nmea')
        assert values['invalid'] == '1'
    finally:
        rc, err = stop_node(proc)
        col.close()
        p.close()
    assert rc == 0, err

