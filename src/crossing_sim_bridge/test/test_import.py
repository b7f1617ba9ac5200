"""External FE import: CSV with metadata header and LS-DYNA ASCII nodout (fixtures in test/data)."""
from pathlib import Path

import numpy as np
import pytest

from crossing_sim_bridge.fe_import import parse_nodout, read_csv, read_nodout, resample_to_output

DATA = Path(__file__).parent / 'data'


def test_csv_units_sign_rate_and_truth():
    r = read_csv(DATA / 'external_fe.csv')
    assert r.fs_hz == 25600.0
    assert r.aba_mps2.size == 32                         # 16 samples at 12.8 kHz -> 25.6 kHz
    # mm/s^2 with sign -1: the 8000 mm/s^2 peak is -8 m/s^2 (the resampler's FIR smooths a little)
    assert r.aba_mps2.min() == pytest.approx(-8.0, abs=0.8)
    assert r.impact_index == 16                          # impact_time_s 0.625 ms
    assert r.direction == 'facing' and r.speed_mps == 10.0 and r.state == 'external'
    assert np.isnan(r.peak_force_n)


def test_csv_missing_metadata_and_bad_units(tmp_path):
    text = (DATA / 'external_fe.csv').read_text()
    p = tmp_path / 'no_axis.csv'
    p.write_text(text.replace('# axis: z\n', ''))
    with pytest.raises(ValueError, match='axis'):
        read_csv(p)
    p.write_text(text.replace('mm/s^2', 'furlong/s^2'))
    with pytest.raises(ValueError, match='units'):
        read_csv(p)
    p.write_text(text.replace('0.000078125,1000.0', '0.00009,1000.0'))
    with pytest.raises(ValueError, match='uniform'):
        read_csv(p)


def test_nodout_fixed_width_skips_rotations():
    t, nodes = parse_nodout(DATA / 'nodout_small')
    assert np.allclose(t, [0.0, 0.02, 0.04])
    assert sorted(nodes) == [11, 22]
    assert np.allclose(nodes[22][:, 2], [30.0, 60.0, 90.0])   # z-accel, not the 9.0 rotations
    assert np.allclose(nodes[11][:, 1], [-2.0, -4.0, -6.0])


def test_nodout_units_axis_and_resampling():
    # mm and ms: 1 unit = 1000 m/s^2; 0.02 ms steps = 50 kHz, resampled to 25.6 kHz
    r = read_nodout(DATA / 'nodout_small', node=11, axis='y', length_unit_m=1e-3, time_unit_s=1e-3,
                    sign=-1.0)
    assert r.fs_hz == 25600.0
    assert r.aba_mps2.size == 2
    assert np.all(r.aba_mps2 > 0)                            # y points down (sign -1): +2000 m/s^2...
    assert r.aba_mps2.max() == pytest.approx(4000.0, rel=0.5)
    with pytest.raises(ValueError, match='node 33'):
        read_nodout(DATA / 'nodout_small', node=33, axis='z', length_unit_m=1e-3, time_unit_s=1e-3)
    with pytest.raises(ValueError, match='axis'):
        read_nodout(DATA / 'nodout_small', node=11, axis='w', length_unit_m=1e-3, time_unit_s=1e-3)


def test_resampling_is_anti_aliased():
    fs = 102400.0
    t = np.arange(8192) / fs
    tone_in_band = np.sin(2 * np.pi * 500 * t)
    tone_above_nyquist = np.sin(2 * np.pi * 20000 * t)       # would alias to 5.6 kHz
    y = resample_to_output(tone_in_band + tone_above_nyquist, fs)
    ref = resample_to_output(tone_in_band, fs)
    core = slice(200, -200)
    assert np.abs(y[core] - ref[core]).max() < 0.01
    assert np.std(ref[core]) == pytest.approx(np.sqrt(0.5), rel=0.02)
