"""The bring-up profile is checked as a whole before anything starts: bad input is one line."""
import subprocess

import pytest
import yaml

from aba_bringup.profile import ProfileError, load_profile


def profile(tmp_path, **cfg):
    path = tmp_path / 'p.yaml'
    path.write_text(yaml.safe_dump({'aba_bringup': {'ros__parameters': cfg}}))
    return path


def test_defaults_every_node_required_none_respawned(tmp_path):
    p = load_profile(str(profile(tmp_path, nodes=['localizer_node', 'aba_record'],
                                 executables=['localizer_node', 'aba-record'])))
    assert p.names == ['localizer_node', 'aba_record']
    assert p.required == {'localizer_node', 'aba_record'}
    assert not any(s.respawn for s in p.specs)
    assert p.stop_order == ['aba_record', 'localizer_node']


def test_respawn_and_required_are_read(tmp_path):
    p = load_profile(str(profile(tmp_path, nodes=['localizer_node', 'detector_node'], respawn=['detector_node'],
                                 required=['localizer_node'], respawn_delay_s=0.5, respawn_max=3)))
    assert [s.respawn for s in p.specs] == [False, True]
    assert p.required == {'localizer_node'} and p.respawn_delay_s == 0.5 and p.respawn_max == 3
    assert p.respawn_max_delay_s == 30.0


@pytest.mark.parametrize('cfg, message', [
    (dict(nodes=[]), 'nodes is empty'),
    (dict(nodes=['detector_node'], executables=['no_such_executable_x']), 'not found on PATH: no_such_executable_x'),
    (dict(nodes=['detector_node'], respawn=['detektor_node']), 'respawn names nodes not in nodes: detektor_node'),
    (dict(nodes=['detector_node'], required=['x']), 'required names nodes not in nodes: x'),
    (dict(nodes=['detector_node'], respawn_delay_s=-1.0), 'respawn_delay_s must be a number >= 0'),
    (dict(nodes=['detector_node'], respawn_delay_s=5.0, respawn_max_delay_s=1.0), 'respawn_max_delay_s must be'),
    (dict(nodes=['detector_node'], respawn_max=-2), 'respawn_max must be an integer >= 0'),
    (dict(nodes=['detector_node'], ready_timeout_s=0), 'ready_timeout_s must be a number > 0'),
    (dict(nodes=['detector_node'], respwan=['detector_node']), 'unknown aba_bringup keys: respwan'),
    (dict(nodes=['detector_node', 'detector_node']), 'nodes named twice: detector_node'),
    (dict(nodes=['detector_node'], stop_order=[]), 'stop_order must list every node once'),
])
def test_bad_profiles_are_one_line_errors(tmp_path, cfg, message):
    with pytest.raises(ProfileError, match=message) as err:
        load_profile(str(profile(tmp_path, **cfg)))
    assert '\n' not in str(err.value)


def test_bad_profile_on_the_command_line_starts_nothing(tmp_path):
    path = profile(tmp_path, nodes=['detector_node', 'x'], executables=['detector_node', 'no_such_executable_x'])
    proc = subprocess.run(['aba-bringup', str(path)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 2
    assert proc.stderr.strip().count('\n') == 0 and 'no_such_executable_x (node x)' in proc.stderr
    assert 'started' not in proc.stdout
