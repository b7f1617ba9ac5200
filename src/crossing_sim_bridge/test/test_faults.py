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
