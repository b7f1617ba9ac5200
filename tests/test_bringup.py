"""Issue 10: aba-bringup starts real nodes from one ROS 2 parameter file, waits until they are up,
forwards SIGINT, and names the node that died."""
import os
import signal
import subprocess
import time
from pathlib import Path

import rclpy
import yaml


def write_profile(tmp_path: Path, nodes: dict, finite=()) -> Path:
    doc = {'aba_bringup': {'ros__parameters': {
        'nodes': list(nodes), 'executables': [n for n in nodes], 'finite_nodes': list(finite),
        'ready_timeout_s': 60.0, 'finish_grace_s': 1.0}}}
    doc.update({name: {'ros__parameters': params} for name, params in nodes.items()})
    path = tmp_path / 'profile.yaml'
    path.write_text(yaml.safe_dump(doc))
    return path


def read_until(proc: subprocess.Popen, text: str, timeout_s: float) -> list[str]:
    lines, deadline = [], time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        line = proc.stdout.readline()
        if not line:
            break
        lines.append(line)
        if text in line:
            return lines
    raise AssertionError(f'{text!r} not seen; got {lines}')


def test_nodes_come_up_and_sigint_stops_them_all_cleanly(tmp_path, register):
    profile = write_profile(tmp_path, {
        'localizer_node': {'register_path': str(register)},
        'detector_node': {'db_path': str(tmp_path / 'h.sqlite')}})
    proc = subprocess.Popen(['aba-bringup', str(profile)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True)
    try:
        read_until(proc, 'all nodes up', 90)
        rclpy.init()
        try:   # the nodes are on the graph under the profile's names, with the profile's parameters
            probe = rclpy.create_node('bringup_probe')
            deadline = time.monotonic() + 20
            while (time.monotonic() < deadline
                   and not {'localizer_node', 'detector_node'} <= set(probe.get_node_names())):
                rclpy.spin_once(probe, timeout_sec=0.1)
            assert {'localizer_node', 'detector_node'} <= set(probe.get_node_names())
        finally:
            rclpy.shutdown()
        proc.send_signal(signal.SIGINT)
        out = proc.communicate(timeout=60)[0]
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == 0, out
    assert 'localizer_node=0' in out and 'detector_node=0' in out, out
    assert (tmp_path / 'h.sqlite').exists()    # the detector really ran with the profile's db_path


def test_a_node_that_dies_is_named_and_the_exit_code_is_non_zero(tmp_path, register):
    profile = write_profile(tmp_path, {
        'detector_node': {'db_path': ''},
        'localizer_node': {'register_path': str(tmp_path / 'missing.csv')}})
    proc = subprocess.run(['aba-bringup', str(profile)], capture_output=True, text=True, timeout=120)
    assert proc.returncode != 0
    assert 'localizer_node' in proc.stderr and 'exited with code' in proc.stderr, proc.stderr
    assert 'detector_node=' in proc.stdout      # the survivor was stopped, not left behind


def test_finite_node_ends_the_run(tmp_path, register):
    """A finite node ending with 0 stops the others and the bring-up exits 0."""
    scenario = Path(__file__).resolve().parents[1] / 'src' / 'crossing_sim_bridge' / 'config' / 'scenario_short.yaml'
    profile = write_profile(tmp_path, {
        'detector_node': {'db_path': ''},
        'sim_bridge_node': {'scenario': str(scenario), 'rate': 0.0, 'wait_for_subscribers': 0,
                            'cache_dir': os.environ.get('ABA_TEST_PASSAGE_CACHE', '/tmp/aba-crossing-test-passages')}},
        finite=['sim_bridge_node'])
    proc = subprocess.run(['aba-bringup', str(profile)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert 'run finished' in proc.stdout
    assert 'sim_bridge_node=0' in proc.stdout and 'detector_node=0' in proc.stdout


def test_profile_without_node_list_is_a_clear_error(tmp_path):
    path = tmp_path / 'bad.yaml'
    path.write_text('detector_node:\n  ros__parameters: {}\n')
    proc = subprocess.run(['aba-bringup', str(path)], capture_output=True, text=True, timeout=30)
    assert proc.returncode == 2
    assert 'aba_bringup.ros__parameters.nodes' in proc.stderr
