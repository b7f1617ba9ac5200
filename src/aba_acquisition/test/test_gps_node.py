"""gps_node end to end: the real receiver logs replayed through a pseudo-terminal."""
import datetime as dt
import math
import os
import threading
import time
import tty
from pathlib import Path

import pytest
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import TwistStamped
from sensor_msgs.msg import NavSatFix, TimeReference

from acq_ros import Collector, assert_nonsense_exits, start_node, stop_node
from aba_acquisition import nmea
from aba_acquisition.gps_node import STANDSTILL_SPEED_MPS
from aba_acquisition.msg_conv import stamp_to_ns
from test_nmea_parser import CORPUS, LOGS, gpsd_tpv, valid_sentences

import pynmea2

CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'gps.yaml'


class Pty:
    """A pseudo-terminal in raw mode; the node opens `path`, the test writes to the master."""

    def __init__(self):
        self.master, self.slave = os.openpty()
        tty.setraw(self.slave)
        self.path = os.ttyname(self.slave)

    def write_paced(self, data: bytes, line_pause_s=0.001):
        for line in data.splitlines(keepends=True):
            view = memoryview(line)
            while view:                       # a full pty buffer takes only part of a write
                view = view[os.write(self.master, view):]
            time.sleep(line_pause_s)

    def close(self):
        for fd in (self.master, self.slave):
            try:
                os.close(fd)
            except OSError:
                pass


def ns_topics(ns):
    return {f'/{ns}/gps/fix': NavSatFix, f'/{ns}/gps/vel': TwistStamped,
            f'/{ns}/gps/time_reference': TimeReference}


def diag_values(collector, node_ns, task):
    """Latest values of the node's diagnostic task as a dict, or None."""
    for arr in reversed(collector.get('/diagnostics')):
        for st in arr.status:
            if st.name == f'gps_node: {task}' and st.hardware_id.endswith(node_ns):
                return {kv.key: kv.value for kv in st.values} | {'_level': st.level[0], '_message': st.message}
    return None


@pytest.fixture(scope='module')
def replay():
    """All corpus logs, each through its own pty and gps_node (in parallel), collected."""
    ptys = {name: Pty() for name in LOGS}
    topics = {'/diagnostics': DiagnosticArray}
    for i, _name in enumerate(LOGS):
        topics |= ns_topics(f'f{i}')
    col = Collector(topics)
    procs = {name: start_node('gps_node', {'port': ptys[name].path, 'baud': 38400, 'stamp_source': 'gps',
                                           'reopen_backoff_initial_s': 0.1}, namespace=f'/f{i}')
             for i, name in enumerate(LOGS)}
    try:
        expected = {}
        for name in LOGS:
            d = nmea.NmeaDecoder()
            events = d.feed((CORPUS / name).read_bytes())
            expected[name] = (d, events)
        # pyserial flushes the input on open: write only once every node has its port open
        assert col.wait_for(lambda: all((diag_values(col, ptys[n].path, 'serial') or {}).get('open') == 'True'
                                        for n in LOGS), 30.0), 'a gps_node did not open its pty'
        writers = [threading.Thread(target=ptys[n].write_paced, args=((CORPUS / n).read_bytes(),), daemon=True)
                   for n in LOGS]
        for w in writers:
            w.start()
        for w in writers:
            w.join(timeout=30.0)
        assert all(p.poll() is None for p in procs.values()), [stop_node(p)[1] for p in procs.values()]
        for i, name in enumerate(LOGS):
            d, events = expected[name]
            n_fix = sum(isinstance(e, nmea.GpsFix) for e in events)
            n_vel = sum(isinstance(e, nmea.GpsVelocity) for e in events)
            n_time = sum(isinstance(e, nmea.GpsTime) for e in events)
            ok = col.wait_for(lambda: (len(col.get(f'/f{i}/gps/fix')) >= n_fix
                                       and len(col.get(f'/f{i}/gps/vel')) >= n_vel
                                       and len(col.get(f'/f{i}/gps/time_reference')) >= n_time), 30.0,
                              procs[name])
            assert ok, (f'{name}: node published too little: {len(col.get(f"/f{i}/gps/fix"))}/{n_fix} fixes, '
                        f'{len(col.get(f"/f{i}/gps/vel"))}/{n_vel} vel, '
                        f'{len(col.get(f"/f{i}/gps/time_reference"))}/{n_time} time; '
                        f'{diag_values(col, ptys[name].path, "nmea")}')
        # the decoder counts reach /diagnostics within a period or two
        for _i, name in enumerate(LOGS):
            port = ptys[name].path
            col.wait_for(lambda: (diag_values(col, port, 'nmea') or {}).get('valid')
                         == str(expected[name][0].stats.valid),
                         5.0)
        yield col, procs, ptys, expected
    finally:
        for p in procs.values():
            stop_node(p)
        col.close()
        for p in ptys.values():
            p.close()


def same(a, b):
    return (math.isnan(a) and math.isnan(b)) or a == pytest.approx(b, abs=1e-9)


@pytest.mark.parametrize('name', LOGS)
def test_node_publishes_the_fixes_of_the_log(replay, name):
    col, procs, ptys, expected = replay
    i = LOGS.index(name)
    d, events = expected[name]
    fixes = [e for e in events if isinstance(e, nmea.GpsFix)]
    msgs = col.get(f'/f{i}/gps/fix')
    assert len(msgs) == len(fixes)
    own = {}
    for s in valid_sentences(name):
        if s[3:6] in ('GGA', 'RMC'):
            m = pynmea2.parse(s)
            own.setdefault((s[3:6], m.timestamp), (m.latitude if m.lat else math.nan,
                                                    m.longitude if m.lon else math.nan))
    for msg, fix in zip(msgs, fixes):
        assert msg.status.status == fix.status and msg.header.frame_id == 'gps'
        if msg.status.status != NavSatFix().status.STATUS_NO_FIX:
            # the log's own position and time of day
            lat, lon = own[(fix.sentence, fix.utc_time)]
            assert msg.latitude == pytest.approx(lat, abs=1e-9) and msg.longitude == pytest.approx(lon, abs=1e-9)
            assert math.isfinite(msg.position_covariance[0]) or msg.position_covariance_type == 0
        else:
            assert math.isnan(msg.latitude) and math.isnan(msg.longitude)
        assert same(msg.altitude, fix.altitude_m)
        assert msg.position_covariance_type == fix.covariance_type
        if fix.utc is not None:     # stamp_source gps: the receiver's UTC with the RMC/ZDA date
            stamp = dt.datetime.fromtimestamp(stamp_to_ns(msg.header.stamp) / 1e9, dt.UTC)
            assert abs((stamp - fix.utc).total_seconds()) < 1e-6
            assert stamp.time().replace(microsecond=0) == fix.utc_time.replace(tzinfo=None, microsecond=0)
    # gpsd's own reading of the same log: every GGA/RMC TPV position and altHAE is published
    good = [m for m in msgs if m.status.status >= 0]
    for t in gpsd_tpv(name, ('GGA', 'RMC')):
        if t.get('mode', 0) >= 2 and 'lat' in t:
            match = [m for m in good if abs(m.latitude - t['lat']) < 1e-7 and abs(m.longitude - t['lon']) < 1e-7]
            assert match, f'{name}: TPV {t} not published'
            if 'altHAE' in t:
                assert any(abs(m.altitude - t['altHAE']) < 1e-3 for m in match if math.isfinite(m.altitude))


@pytest.mark.parametrize('name', LOGS)
def test_node_velocity_and_time_reference(replay, name):
    col, procs, ptys, expected = replay
    i = LOGS.index(name)
    d, events = expected[name]
    vels = [e for e in events if isinstance(e, nmea.GpsVelocity)]
    msgs = col.get(f'/f{i}/gps/vel')
    assert len(msgs) == len(vels)
    for msg, v in zip(msgs, vels):
        if math.isfinite(v.course_deg):
            assert math.hypot(msg.twist.linear.x, msg.twist.linear.y) == pytest.approx(v.speed_mps, abs=1e-9)
        elif v.speed_mps < STANDSTILL_SPEED_MPS:     # stationary receivers leave the course empty
            assert msg.twist.linear.x == 0.0 and msg.twist.linear.y == 0.0
        else:
            assert math.isnan(msg.twist.linear.x) and math.isnan(msg.twist.linear.y)
        if math.isfinite(v.course_deg) and v.speed_mps > 0:
            assert math.degrees(math.atan2(msg.twist.linear.x, msg.twist.linear.y)) % 360 == \
                pytest.approx(v.course_deg % 360, abs=1e-6)
    times = [e for e in events if isinstance(e, nmea.GpsTime)]
    trefs = col.get(f'/f{i}/gps/time_reference')
    assert [stamp_to_ns(m.time_ref) for m in trefs] == [round(e.utc.timestamp() * 1e6) * 1000 for e in times]
    assert all(m.source == 'gps' for m in trefs)


@pytest.mark.parametrize('name', ['firefly-II.log', 'gp-320fw-2019-04-07-coldboot.log', 'hemi.log'])
def test_bad_input_is_counted_on_diagnostics(replay, name):
    col, procs, ptys, expected = replay
    d, _ = expected[name]
    values = diag_values(col, ptys[name].path, 'nmea')
    assert values is not None
    for key in ('valid', 'bad_checksum', 'no_checksum', 'binary', 'collided', 'garbage', 'comment', 'ignored'):
        assert values[key] == str(d.stats.as_dict()[key]), key
    if d.stats.rejected:
        assert int(values['bad_checksum']) + int(values['no_checksum']) > 0
    assert all(p.poll() is None for p in procs.values())          # nothing crashed


def test_binary_garbage_then_fix_and_reopen_after_unplug(tmp_path):
    link = tmp_path / 'gps0'
    first = Pty()
    link.symlink_to(first.path)
    col = Collector({'/gps/fix': NavSatFix, '/diagnostics': DiagnosticArray})
    proc = start_node('gps_node', {'port': str(link), 'reopen_backoff_initial_s': 0.1,
                                   'reopen_backoff_max_s': 0.4})
    utc = dt.datetime(2026, 1, 2, 3, 4, 5, tzinfo=dt.UTC)
    epoch = ('\r\n'.join(nmea.format_sentences(utc, 52.0, 4.3, 50.0, 20.0, 90.0)) + '\r\n').encode()
    try:
        assert col.wait_for(lambda: (diag_values(col, str(link), 'serial') or {}).get('open') == 'True', 20.0, proc)
        first.write_paced(b'\x00\x00\xff\xfe garbage \xc3\x28\n$GPGGA,12*\r\n' + bytes(range(256)) + b'\n' + epoch)
        assert len(col.wait_count('/gps/fix', 1, 20.0, proc)) == 1
        # unplug: the master goes away, then the device comes back under the same name
        first.close()
        link.unlink()
        col.wait_for(lambda: (diag_values(col, str(link), 'serial') or {}).get('open') == 'False', 10.0)
        second = Pty()
        link.symlink_to(second.path)
        assert col.wait_for(lambda: (diag_values(col, str(link), 'serial') or {}).get('opens') == '2', 15.0, proc)
        second.write_paced(epoch)
        fixes = col.wait_count('/gps/fix', 2, 20.0, proc)
        assert len(fixes) == 2 and fixes[1].latitude == pytest.approx(52.0, abs=1e-7)
        values = diag_values(col, str(link), 'nmea')
        # line 1 has no `$` (garbage), `$GPGGA,12*` no checksum, the 0..255 bytes binary after a `$`
        assert int(values['garbage']) >= 2 and int(values['no_checksum']) >= 1 and int(values['binary']) >= 1
        assert int(diag_values(col, str(link), 'serial')['port_errors']) >= 1
        second.close()
    finally:
        rc, err = stop_node(proc)
        col.close()
    assert rc == 0, err


def test_starts_with_the_params_file_and_reports_no_fix():
    p = Pty()
    col = Collector({'/gps/fix': NavSatFix, '/diagnostics': DiagnosticArray})
    proc = start_node('gps_node', {'port': p.path}, params_file=CONFIG)
    try:
        assert col.wait_for(lambda: (diag_values(col, p.path, 'serial') or {}).get('open') == 'True', 20.0, proc)
        p.write_paced(b'$GPGGA,,,,,,0,00,99.99,,,,,,*48\r\n')
        fixes = col.wait_count('/gps/fix', 1, 20.0, proc)
        assert fixes and fixes[0].status.status == NavSatFix().status.STATUS_NO_FIX
        assert math.isnan(fixes[0].latitude) and fixes[0].position_covariance_type == 1
    finally:
        rc, err = stop_node(proc)
        col.close()
        p.close()
    assert rc == 0, err


NONSENSE = [({'baud': 0}, "'baud'"), ({'stamp_source': 'gpsd'}, "'stamp_source'"),
            ({'uere_m': -1.0}, "'uere_m'"), ({'baud': 'fast'}, 'baud')]


def test_nonsense_parameters_exit_non_zero():
    """Each bad parameter set stops the node at start-up with exit code 2 and a clear line."""
    assert_nonsense_exits('gps_node', NONSENSE)
