"""Issue 17 clock check: the PC clock against GPS time, core and end to end (a GPS on a pty whose
NMEA time is 2 s off -> ERROR on /diagnostics and in the recorded run's metadata)."""
import datetime as dt
import json
import math
import threading
import time

import pytest
import yaml
from diagnostic_msgs.msg import DiagnosticArray

from acq_ros import Collector, start_node, stop_node
from aba_acquisition import nmea
from aba_acquisition.clock_check import ERROR, OK, STALE, WARN, ClockCheck
from test_gps_node import Pty, diag_values

S = 1_000_000_000


class FakeClock:
    def __init__(self):
        self.t = 0.0

    def __call__(self):
        return self.t


def test_offset_is_the_least_delayed_sample_and_levels_follow_the_thresholds():
    c = ClockCheck()
    assert c.status()[0] == STALE and math.isnan(c.offset_s)
    gps = 1_700_000_000 * S
    for delay_ms in (300, 120, 20, 250):      # serial delays on top of a true offset of 0
        c.add(gps + delay_ms * 1_000_000, gps)
    assert c.offset_s == pytest.approx(0.020) and c.status()[0] == OK
    c.add(gps + 2 * S, gps)                   # one late sample does not make the clock wrong
    assert c.status()[0] == OK


@pytest.mark.parametrize('offset_s, level', [(0.03, OK), (-0.03, OK), (0.2, WARN), (-0.2, WARN),
                                             (2.0, ERROR), (-2.0, ERROR)])
def test_levels(offset_s, level):
    c = ClockCheck(window=4)
    gps = 1_700_000_000 * S
    for _ in range(4):
        c.add(gps + int(offset_s * S), gps)
    assert c.status()[0] == level
    assert c.summary()['level'] == ('OK', 'WARN', 'ERROR')[level]
    assert c.summary()['max_abs_offset_s'] == pytest.approx(abs(offset_s))


def test_stale_without_gps_time_and_worst_level_kept():
    clock = FakeClock()
    c = ClockCheck(window=1, stale_s=5.0, clock=clock)
    c.add(3 * S, 1 * S)
    c.add(1 * S, 1 * S)
    assert c.status()[0] == OK and c.summary()['level'] == 'ERROR'   # the run had a wrong clock
    clock.t = 6.0
    assert c.status()[0] == STALE


def test_bad_thresholds():
    with pytest.raises(ValueError):
        ClockCheck(warn_s=1.0, error_s=0.5)


def test_gps_on_a_pty_two_seconds_off_is_an_error_on_diagnostics_and_in_the_run_metadata(tmp_path):
    pty = Pty()
    col = Collector({'/diagnostics': DiagnosticArray})
    out = tmp_path / 'run'
    gps = start_node('gps_node', {'port': pty.path})
    rec = start_node('aba-record', {'output': str(out), 'topics': ['gps/time_reference']})
    stop_writing = threading.Event()

    def receiver_two_seconds_behind() -> None:
        while not stop_writing.is_set():
            utc = dt.datetime.now(dt.UTC) - dt.timedelta(seconds=2)
            pty.write_paced(('\r\n'.join(nmea.format_sentences(utc, 52.0, 4.3, 50.0, 20.0, 90.0)) + '\r\n').encode())
            time.sleep(0.2)

    writer = threading.Thread(target=receiver_two_seconds_behind, daemon=True)
    try:
        assert col.wait_for(lambda: (diag_values(col, pty.path, 'serial') or {}).get('open') == 'True', 30.0, gps)
        writer.start()
        assert col.wait_for(lambda: (diag_values(col, pty.path, 'clock') or {}).get('_level') == ERROR, 30.0, gps), \
            diag_values(col, pty.path, 'clock')
        clock = diag_values(col, pty.path, 'clock')
        assert 1.9 < float(clock['offset_s']) < 2.5 and 'ahead of GPS time' in clock['_message']
        time.sleep(1.0)        # the recorder has its samples too
    finally:
        stop_writing.set()
        writer.join(5)
        rc_rec, err_rec = stop_node(rec, 30.0)
        rc_gps, err_gps = stop_node(gps)
        col.close()
        pty.close()
    assert rc_rec == 0 and rc_gps == 0, err_rec + err_gps
    custom = yaml.safe_load((out / 'metadata.yaml').read_text())['rosbag2_bagfile_information']['custom_data']
    summary = json.loads(custom['clock_check'])
    assert summary['level'] == 'ERROR' and 1.9 < summary['offset_s'] < 2.5 and summary['samples'] > 0
