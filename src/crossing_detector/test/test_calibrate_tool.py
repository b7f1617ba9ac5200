"""`crossing-calibrate` from a real MCAP bag of passages and from crossing-sim truth files."""
import json
import subprocess

import numpy as np
import pytest

from aba_acquisition.bag import BagWriter
from crossing_detector.assess import DEFAULT_CONFIG
from crossing_detector.calibration import Calibration
from crossing_detector.evaluation import OK, evaluate
from crossing_detector.passage_conv import passage_to_msg

from synthetic_passages import synthetic_passage

SPEEDS = (20.0, 25.0, 30.0, 35.0, 40.0)


def write_bag(path, passages):
    with BagWriter(path) as w:
        for i, p in enumerate(passages):
            w.write('crossings/passage', 'aba_msgs/msg/CrossingPassage', passage_to_msg(p), p.stamp_ns + i)


def run(*args):
    return subprocess.run(['crossing-calibrate', *map(str, args)], capture_output=True, text=True, timeout=60)


def test_from_bag_speed_model_and_filters(tmp_path):
    passages = [synthetic_passage('nominal', crossing_id='N1', speed_mps=v, seed=i) for i, v in enumerate(SPEEDS)]
    passages += [synthetic_passage('nominal', crossing_id='N1', wheel='rear', speed_mps=v, seed=10 + i)
                 for i, v in enumerate(SPEEDS[:2])]
    passages.append(synthetic_passage('type1', crossing_id='N1', speed_mps=60.0, complete=False,
                                      flags=['clipped']))
    passages.append(synthetic_passage('type1', crossing_id='BAD', speed_mps=30.0))   # filtered out
    bag = tmp_path / 'nominal.mcap'
    write_bag(bag, passages)
    out = tmp_path / 'cal.yaml'
    r = run('--bag', bag, '--crossing-id', 'N1', '--out', out)
    assert r.returncode == 0, r.stderr
    assert '7 nominal passages' in r.stdout and 'skipped N1' in r.stderr and 'incomplete (clipped)' in r.stderr
    cal = Calibration.load(out)
    assert set(cal.models) == {('54E1-1:9', 'facing', 'leading'), ('54E1-1:9', 'facing', 'rear')}
    m = cal.models[('54E1-1:9', 'facing', 'leading')]
    assert (m.n_references, m.speed_min_mps, m.speed_max_mps) == (5, 20.0, 40.0)
    assert m.exponent == pytest.approx(2.0, abs=0.1)   # burst amplitudes grow with v: power with v^2
    # the detector with this file sees a nominal passage as nominal (SAWP[band1] ~ 1 at the impact)
    ev = evaluate(synthetic_passage('nominal', speed_mps=32.0, seed=77), cal, DEFAULT_CONFIG)
    assert ev.level == OK and ev.assessment.sawp_band1_at_impact == pytest.approx(1.0, abs=0.1)


def write_truth(stem, state='nominal', speed_mps=30.0, **extra):
    p = synthetic_passage('nominal', speed_mps=speed_mps, seed=int(speed_mps))
    np.save(f'{stem}.npy', p.aba)
    meta = {'fs_hz': p.sample_rate_hz, 'n_samples': int(p.aba.size), 'impact_index': p.impact_index,
            'state': state, 'speed_mps': speed_mps, 'direction': 'trailing', **extra}
    with open(f'{stem}.json', 'w') as f:
        json.dump(meta, f)
    return f'{stem}.npy'


def test_from_truth_files(tmp_path):
    files = [write_truth(tmp_path / f'p{int(v)}', speed_mps=v) for v in (20.0, 30.0, 40.0)]
    files.append(write_truth(tmp_path / 'rear', speed_mps=30.0, crossing_type='60E1-1:12', wheel='rear'))
    out = tmp_path / 'cal.yaml'
    r = run('--truth', *files, '--crossing-type', '54E1-1:9', '--out', out)
    assert r.returncode == 0, r.stderr
    cal = Calibration.load(out)
    assert set(cal.models) == {('54E1-1:9', 'trailing', 'leading'), ('60E1-1:12', 'trailing', 'rear')}
    assert cal.models[('54E1-1:9', 'trailing', 'leading')].n_references == 3
    assert cal.lookup('60E1-1:12', 'trailing', 'rear', 30.0).state == 'ok'


def test_refuses_degraded_truth_and_missing_type(tmp_path):
    bad = write_truth(tmp_path / 'deg', state='type1')
    r = run('--truth', bad, '--crossing-type', '54E1-1:9', '--out', tmp_path / 'c.yaml')
    assert r.returncode == 2 and "state 'type1'" in r.stderr and not (tmp_path / 'c.yaml').exists()
    good = write_truth(tmp_path / 'nom')
    r = run('--truth', good, '--out', tmp_path / 'c.yaml')
    assert r.returncode == 2 and '--crossing-type' in r.stderr
    r = run('--out', tmp_path / 'c.yaml')
    assert r.returncode == 2
