"""Fault injection on the simulator's input: a scenario whose work would not end is refused
with one line, quickly, instead of running at 100 % CPU with growing memory."""
import subprocess
from pathlib import Path

import pytest
import yaml

CONFIG = Path(__file__).resolve().parents[1] / 'config'


@pytest.mark.parametrize('profile,words', [
    ([[0, 0.001]], 'below the minimum'),                 # the 0.001 km/h
    ([[0, 30], [100, 0.01]], 'below the minimum'),
])
def test_route_check_with_an_absurd_speed_ends_with_one_line(tmp_path, profile, words):
    data = yaml.safe_load((CONFIG / 'scenario_short.yaml').read_text())
    data['speed']['profile'] = profile
    path = tmp_path / 'slow.yaml'
    path.write_text(yaml.safe_dump(data))
    proc = subprocess.run(['crossing-sim', 'route', str(path), '--check'], capture_output=True, text=True,
                          timeout=120)
    err = proc.stderr.strip()
    assert proc.returncode == 2 and 'Traceback' not in err, err
    assert words in err and err.count('\n') == 0


def test_a_run_longer_than_a_day_is_refused():
    from crossing_sim_bridge.scenario import ScenarioError, scenario_from_dict
    data = yaml.safe_load((CONFIG / 'scenario_short.yaml').read_text())
    data['route'] = {'points': [[52.09, 5.11], [52.40, 5.11]]}      # 34 km
    data['speed'] = {'unit': 'km/h', 'profile': [[0, 1.0]]}           # at the slowest speed: 34 h
    with pytest.raises(ScenarioError, match='more than 24 h'):
        scenario_from_dict(data, CONFIG)
    data['speed'] = {'unit': 'km/h', 'profile': [[0, 2.0]]}           # 17 h is allowed
    assert scenario_from_dict(data, CONFIG).duration_s == pytest.approx(34.5e3 / (2 / 3.6), rel=0.01)


# ----------------------------------------------------------------------------- fast replay, slow reader

SLOW_SUBSCRIBER = r'''
import sys, time
from aba_acquisition.qos import use_fastdds_profile
if sys.argv[1] == 'LOSSLESS_QOS':
    use_fastdds_profile()               # as the localizer and the recorder do now
import rclpy
from aba_msgs.msg import Tacho
from aba_acquisition import qos
rclpy.init()
node = rclpy.create_node('slow_subscriber')
got = []
def on_tacho(msg):
    got.append(msg.pulses)
    time.sleep(0.003)                   # callbacks slower than the replay, like a loaded localizer
node.create_subscription(Tacho, 'slow_tacho', on_tacho, getattr(qos, sys.argv[1]))
print('ready', flush=True)
last, deadline = time.monotonic(), time.monotonic() + 120
while time.monotonic() < deadline and (not got or time.monotonic() - last < 5.0):
    n = len(got)
    rclpy.spin_once(node, timeout_sec=0.1)
    if len(got) != n:
        last = time.monotonic()
print(len(got), int(got == sorted(got) and len(set(got)) == len(got)), flush=True)
'''

FAST_PUBLISHER = r'''
import sys, time
from aba_acquisition.qos import use_fastdds_profile
use_fastdds_profile()                   # the bridge's writer profile
import rclpy
from rclpy.duration import Duration
from aba_msgs.msg import Tacho
from aba_acquisition.qos import STREAM_QOS
rclpy.init()
node = rclpy.create_node('fast_publisher')
pub = node.create_publisher(Tacho, 'slow_tacho', STREAM_QOS)
deadline = time.monotonic() + 60
while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
    time.sleep(0.02)
for i in range(int(sys.argv[1])):
    pub.publish(Tacho(pulses=i))
    if i % 100 == 99:                   # the bridge's acknowledgement wait, within the writer's depth
        pub.wait_for_all_acked(Duration(seconds=60))
print(int(pub.wait_for_all_acked(Duration(seconds=60))), flush=True)
'''


@pytest.mark.parametrize('profile', ['STREAM_QOS', 'LOSSLESS_QOS'])
def test_fast_replay_into_a_slow_reader(profile):
    """The bridge's fast mode into a reader whose callbacks fall behind: the old keep-last reader
    acknowledges on arrival and then overwrites what its callbacks have not taken (the issue's
    lost tacho readings); the keep-all LOSSLESS_QOS reader with its resource limit
    (`use_fastdds_profile`, as the localizer and the recorder now run) loses nothing, the
    writer waits for it."""
    import sys
    n = 2000
    import os
    from aba_acquisition.qos import _PROFILE_VARS
    env = {k: v for k, v in os.environ.items() if k not in _PROFILE_VARS}   # each side sets its own
    sub = subprocess.Popen([sys.executable, '-c', SLOW_SUBSCRIBER, profile], stdout=subprocess.PIPE, text=True,
                           env=env)
    pub = None
    try:
        assert sub.stdout.readline().strip() == 'ready'
        pub = subprocess.Popen([sys.executable, '-c', FAST_PUBLISHER, str(n)], stdout=subprocess.PIPE, text=True,
                               env=env)
        acked = pub.communicate(timeout=180)[0].strip()
        received, in_order = map(int, sub.communicate(timeout=180)[0].split())
    finally:
        for proc in (sub, pub):
            if proc is not None and proc.poll() is None:
                proc.kill()
                proc.wait()
    assert acked == '1' and in_order
    if profile == 'LOSSLESS_QOS':
        assert received == n
    else:
        assert received < n             # the overwrite LOSSLESS_QOS is there for
