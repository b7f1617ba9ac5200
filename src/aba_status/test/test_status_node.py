"""aba-status as a real process: what arrives on /diagnostics_agg, gps/fix and crossings/assessment
is served on /api/status (newest assessment first) and on the page; a port in use or nonsense
parameters stop it with one line and exit code 2."""
import json
import math
import socket
import time
import urllib.request

import rclpy
from aba_msgs.msg import CrossingAssessment, CrossingHealth
from diagnostic_msgs.msg import DiagnosticArray
from sensor_msgs.msg import NavSatFix, NavSatStatus

from aba_acquisition.diagnostics import make_status
from aba_acquisition.qos import EVENT_QOS, SENSOR_QOS
from acq_ros import assert_nonsense_exits, start_node, stop_node

KEYS = {'run_id', 'coach_level', 'gps', 'sensors', 'recording', 'disk_free_gb', 'last_assessments'}


def free_port() -> int:
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        return s.getsockname()[1]


def get(url: str) -> str:
    with urllib.request.urlopen(url, timeout=5) as resp:
        return resp.read().decode()


def wait_http(url: str, proc, timeout_s: float = 60.0) -> None:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        assert proc.poll() is None, proc.stderr.read()
        try:
            get(url)
            return
        except OSError:
            time.sleep(0.2)
    raise AssertionError(f'{url} not served')


def assessment(crossing_id: str, level: int, message: str) -> CrossingAssessment:
    m = CrossingAssessment(run_id='run-7', crossing_id=crossing_id, crossing_type='54E1-1:9', direction=1, wheel=0,
                           channel_name='a1_left_z', speed_mps=10.0, assessed=True, level=level, message=message)
    m.header.stamp.sec = 1_700_000_000
    return m


def test_serves_what_the_chain_publishes(tmp_path):
    port = free_port()
    proc = start_node('aba-status', {'port': port, 'disk_path': str(tmp_path)})
    base = f'http://127.0.0.1:{port}'
    rclpy.init()
    node = rclpy.create_node('status_test_publisher')
    agg = node.create_publisher(DiagnosticArray, '/diagnostics_agg', 10)
    fix = node.create_publisher(NavSatFix, 'gps/fix', SENSOR_QOS)
    ass = node.create_publisher(CrossingAssessment, 'crossings/assessment', EVENT_QOS)
    health = node.create_publisher(CrossingHealth, 'crossings/health', EVENT_QOS)
    try:
        wait_http(base + '/api/status', proc)
        first = json.loads(get(base + '/api/status'))
        assert KEYS <= set(first) and first['coach_level'] == 'STALE'   # nothing heard yet: never OK
        assert first['gps']['level'] == 'STALE' and first['disk_free_gb'] > 0
        while ass.get_subscription_count() == 0 or agg.get_subscription_count() == 0:
            rclpy.spin_once(node, timeout_sec=0.1)
        for m in (assessment('D1', 0, 'nominal'), assessment('D6', 2, 'type 2 severity 3.1')):
            ass.publish(m)
        while health.get_subscription_count() == 0:
            rclpy.spin_once(node, timeout_sec=0.1)
        health.publish(CrossingHealth(run_id='run-7', crossing_id='D6', direction=0, verdict='type2', confidence=0.97,
                                      passages=2, wheels=2, level=2, message='type 2 on both wheels'))
        deadline = time.monotonic() + 30
        status = first
        while time.monotonic() < deadline:
            arr = DiagnosticArray(status=[
                make_status('/coach', '', 1, 'WARN detector_node: no calibration'),
                make_status('/coach/detector_node', '', 1, 'no calibration', {'age_s': 0.4}),
                make_status('/coach/aba_record/recording', 'aba-record', 0, 'recording 0.8 MB/s',
                            {'file_mb': 12.5, 'written': 300, 'dropped': 0, 'path': str(tmp_path / 'run'),
                             'run_id': 'run-7', 'state': 'recording'}),
                make_status('/coach/topics/tacho', '', 0, 'receiving')])
            agg.publish(arr)
            f = NavSatFix(latitude=52.1, longitude=5.1, altitude=40.0, position_covariance_type=2,
                          position_covariance=[2.25, 0, 0, 0, 1.0, 0, 0, 0, 9.0])
            f.status.status = NavSatStatus.STATUS_FIX
            fix.publish(f)
            status = json.loads(get(base + '/api/status'))
            if (len(status['last_assessments']) == 2 and status['last_crossings'] and status['coach_level'] == 'WARN'
                    and status['gps']['fixed']):
                break
            rclpy.spin_once(node, timeout_sec=0.2)
        assert [a['crossing_id'] for a in status['last_assessments']] == ['D6', 'D1']   # newest first
        assert status['last_assessments'][0]['level'] == 'ERROR'
        assert status['last_assessments'][0]['direction'] == 'trailing'
        assert status['coach_level'] == 'WARN' and status['run_id'] == 'run-7'
        assert status['last_crossings'][0] | {'time_utc': None} == {
            'run_id': 'run-7', 'crossing_id': 'D6', 'time_utc': None, 'direction': 'facing', 'verdict': 'type2',
            'confidence': 0.97, 'passages': 2, 'wheels': 2, 'level': 'ERROR', 'message': 'type 2 on both wheels'}
        assert math.isclose(status['gps']['horizontal_sigma_m'], 1.5)
        assert status['recording']['file_mb'] == 12.5 and status['recording']['path'] == str(tmp_path / 'run')
        assert {s['name']: s['level'] for s in status['sensors']} == {'detector_node': 'WARN', '/tacho': 'OK'}
        page = get(base + '/')   # static: its script renders /api/status (tests/test_operator_page.py)
        assert "fetch('/api/status'" in page and 'const POLL_MS = 1000;' in page
        # a second instance on the same port: one line, exit code 2, the first one keeps serving
        clash = start_node('aba-status', {'port': port})
        clash.wait(60)
        err = clash.stderr.read().strip()
        assert clash.returncode == 2 and err.count('\n') == 0 and 'address already in use' in err.lower(), err
        assert json.loads(get(base + '/api/status'))['run_id'] == 'run-7'
    finally:
        node.destroy_node()
        rclpy.shutdown()
        rc, err = stop_node(proc)
    assert rc == 0, err


def test_nonsense_parameters_exit_non_zero():
    assert_nonsense_exits('aba-status', [
        ({'port': 70000}, "'port'"),
        ({'bind': 'my laptop'}, "'bind'"),
        ({'max_assessments': 0}, "'max_assessments'"),
    ])
