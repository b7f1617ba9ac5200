"""TrackVibration: plain-track ABA, speed dependent, deterministic, independent of block cuts."""
import numpy as np
import pytest
from scipy import signal

from aba_acquisition.track_vibration import TrackVibration

FS = 25600.0


def rms(x):
    return float(np.sqrt(np.mean(np.asarray(x, float) ** 2)))


def test_shape_dtype_and_plausible_level():
    x = TrackVibration(3, FS, seed=7).next_block(25600, 21.0)
    assert x.shape == (3, 25600) and x.dtype == np.float32
    for ch in x:
        assert 5.0 < rms(ch) < 50.0           # a few to some tens of m/s^2 on plain track


def test_same_seed_same_output_other_seed_differs():
    a = TrackVibration(2, FS, seed=3).next_block(5000, 15.0)
    b = TrackVibration(2, FS, seed=3).next_block(5000, 15.0)
    c = TrackVibration(2, FS, seed=4).next_block(5000, 15.0)
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    assert not np.allclose(a[0], a[1])        # channels are not copies of each other


def test_output_does_not_depend_on_block_cuts():
    whole = TrackVibration(4, FS, seed=11).next_block(20000, 21.0)
    tv = TrackVibration(4, FS, seed=11)
    cut = np.hstack([tv.next_block(n, 21.0) for n in (1, 1279, 1280, 7000, 0, 10440)])
    np.testing.assert_allclose(cut, whole, atol=1e-4 * rms(whole))


def test_sleeper_passing_frequency_35hz_at_21mps():
    """Thesis 2.3: 35 Hz at 21 m/s = V / 0.6 m sleeper spacing."""
    tv = TrackVibration(1, FS, seed=1)
    x = tv.next_block(4 * 25600, 21.0)[0]
    f, p = signal.welch(x, FS, nperseg=25600)
    band = (f > 15) & (f < 60)
    assert f[band][np.argmax(p[band])] == pytest.approx(35.0, abs=1.0)
    assert tv.sleeper_frequency_hz == pytest.approx(35.0)
    y = TrackVibration(1, FS, seed=1).next_block(4 * 25600, 12.0)[0]
    f, p = signal.welch(y, FS, nperseg=25600)
    assert f[band][np.argmax(p[band])] == pytest.approx(20.0, abs=1.0)


def test_energy_rises_with_speed_and_floor_at_standstill():
    """Thesis 4.3.1: vibration energy increases with train speed."""
    levels = []
    for v in (5.0, 10.0, 21.0, 35.0):
        tv = TrackVibration(1, FS, seed=5)
        tv.next_block(10, v)
        levels.append(rms(tv.next_block(25600, v)))
    assert all(b > 1.3 * a for a, b in zip(levels, levels[1:]))
    still = TrackVibration(1, FS, seed=5, noise_floor_mps2=0.05).next_block(25600, 0.0)
    assert 0.03 < rms(still) < 0.08


def test_speed_ramps_within_a_block():
    tv = TrackVibration(1, FS, seed=2)
    tv.next_block(100, 0.0)
    ramp = tv.next_block(51200, 30.0)[0]
    assert rms(ramp[:5000]) < 0.3 * rms(ramp[-5000:])


@pytest.mark.parametrize('kwargs', [dict(n_channels=0), dict(fs_hz=1000.0), dict(sleeper_fraction=1.0),
                                    dict(channel_gains=[1.0, 2.0])])
def test_bad_arguments_raise(kwargs):
    args = dict(n_channels=1, fs_hz=FS, seed=0) | kwargs
    with pytest.raises(ValueError):
        TrackVibration(**args)


def test_bad_speed_raises():
    with pytest.raises(ValueError):
        TrackVibration(1, FS, 0).next_block(10, float('nan'))
