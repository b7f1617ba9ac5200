"""`crossing-sim passage` end to end: a real subprocess writing .npy and .json."""
import json
import subprocess
import sys

import numpy as np


def test_passage_tool_writes_npy_and_truth(tmp_path):
    out = tmp_path / 'p.npy'
    params = tmp_path / 'params.yaml'
    params.write_text('vehicle:\n  unsprung_mass_kg: 800.0\n')
    cmd = [sys.executable, '-m', 'crossing_sim_bridge.cli_sim', 'passage', '--state', 'type1',
           '--speed-kmh', '32', '--direction', 'facing', '--out', str(out), '--params', str(params),
           '--before-m', '1.0', '--after-m', '1.0']
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    aba = np.load(out)
    truth = json.loads(out.with_suffix('.json').read_text())
    assert aba.dtype == np.float32 and aba.size == truth['n_samples']
    assert truth['fs_hz'] == 25600.0 and truth['state'] == 'type1' and truth['direction'] == 'facing'
    assert truth['speed_mps'] == 32 / 3.6
    assert 0 <= truth['nose_index'] < truth['impact_index'] < aba.size
    assert truth['peak_contact_force_n'] > truth['static_load_n'] == 84300.0


def test_passage_tool_rejects_bad_params(tmp_path):
    params = tmp_path / 'bad.yaml'
    params.write_text('track:\n  n_bays: 40.0\n')
    cmd = [sys.executable, '-m', 'crossing_sim_bridge.cli_sim', 'passage', '--state', 'nominal',
           '--speed-kmh', '30', '--direction', 'trailing', '--out', str(tmp_path / 'x.npy'),
           '--params', str(params)]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and 'n_bays' in res.stderr
    assert not (tmp_path / 'x.npy').exists()
