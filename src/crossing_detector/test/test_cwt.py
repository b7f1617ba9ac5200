"""CWT and SAWP against pycwt (Torrence & Compo reference implementation) and physical properties."""
import numpy as np
import pycwt
import pytest

from crossing_detector import cwt, sawp
from crossing_detector.assess import DetectorConfig, sawp_band1, sawp_curves
from test_cwt_synth import FS_HZ, window

CFG = DetectorConfig()
BANDS = CFG.bands_hz


def pycwt_sawp(x, fs, band, dj):
    """eq. 5.2 evaluated on pycwt's transform at the same scales."""
    s = sawp.band_scales_s(band, dj)
    w, sj, *_ = pycwt.cwt(np.asarray(x, dtype=float), 1.0 / fs, freqs=cwt.scale_to_frequency_hz(s))
    np.testing.assert_allclose(sj, s, rtol=1e-12)          # identical scales
    return dj / (fs * cwt.C_DELTA) * np.sum(np.abs(w) ** 2 / sj[:, None], axis=0)


@pytest.fixture(scope='module')
def passage():
    return window(n=51200, a1=60.0, a2=30.0, extra_delay_s=0.012, extra_amplitude=25.0, seed=3)


def test_constants_are_torrence_compo():
    assert cwt.FOURIER_FACTOR == pytest.approx(1.033, abs=5e-4)
    assert cwt.FOURIER_FACTOR == pytest.approx(pycwt.Morlet(6).flambda(), rel=1e-12)
    assert cwt.C_DELTA == pycwt.Morlet(6).cdelta


def test_band_grid_lies_in_band_and_steps_by_dj():
    for band in BANDS:
        f = cwt.band_frequencies_hz(*band, CFG.dj)
        assert f.size >= 5
        assert np.all((f >= band[0]) & (f <= band[1]))
        np.testing.assert_allclose(np.diff(np.log2(f)), -CFG.dj, rtol=1e-9)
        # no grid point just outside the band was left out
        assert f[0] * 2 ** CFG.dj > band[1] and f[-1] * 2 ** -CFG.dj < band[0]
    # the picture's 150-1500 Hz grid contains the detection scales exactly (one grid)
    pic = cwt.band_frequencies_hz(150.0, 1500.0, CFG.dj)
    for band in BANDS:
        assert np.isin(np.round(cwt.band_frequencies_hz(*band, CFG.dj), 9), np.round(pic, 9)).all()


def test_full_rate_cwt_matches_pycwt(passage):
    s = sawp.band_scales_s(BANDS[1], CFG.dj)
    ours = cwt.cwt(passage, FS_HZ, s)
    ref, *_ = pycwt.cwt(passage.astype(float), 1 / FS_HZ, freqs=cwt.scale_to_frequency_hz(s))
    peak = np.abs(ref).max()
    assert np.abs(np.abs(ours) - np.abs(ref)).max() / peak < 1e-6


@pytest.mark.parametrize('band', BANDS)
def test_full_rate_sawp_peak_matches_pycwt_1e6(passage, band):
    ref = pycwt_sawp(passage, FS_HZ, band, CFG.dj)
    ours = sawp.sawp_reference(passage, FS_HZ, [band], CFG.dj)[0]
    assert abs(ours.max() - ref.max()) / ref.max() < 1e-6
    assert np.abs(ours - ref).max() / ref.max() < 1e-6


@pytest.mark.parametrize('band', BANDS)
@pytest.mark.parametrize('dtype', ['float64', 'float32'])
def test_fast_path_within_half_percent_of_pycwt(passage, band, dtype):
    ref = pycwt_sawp(passage, FS_HZ, band, CFG.dj)
    fast = sawp.sawp_fast(passage, FS_HZ, [band], CFG.dj, dtype)[0]
    assert fast.shape == passage.shape
    assert abs(fast.max() - ref.max()) / ref.max() < 5e-3
    assert np.abs(fast - ref).max() / ref.max() < 5e-3
    # in practice far better: keep that margin visible
    assert np.abs(fast - ref).max() / ref.max() < 1e-3
    assert np.argmax(fast) == pytest.approx(np.argmax(ref), abs=1)


def test_fast_path_actually_decimates():
    nfft, bands = sawp.fast_plan(51200, FS_HZ, tuple(BANDS), CFG.dj)
    decimations = [b[2] for b in bands]
    assert min(decimations) >= 4            # the bands lie far below the 12.8 kHz Nyquist
    assert all(nfft % d == 0 for d in decimations)


def test_other_sample_rates_and_odd_lengths(passage):
    for fs, n in ((8000.0, 9001), (51200.0, 40000)):
        x = window(n=n, fs_hz=fs, seed=5)
        ref = pycwt_sawp(x, fs, BANDS[0], CFG.dj)
        fast = sawp.sawp_fast(x, fs, [BANDS[0]], CFG.dj)[0]
        assert np.abs(fast - ref).max() / ref.max() < 5e-3


@pytest.mark.parametrize('bands', [BANDS, ((460.0, 650.0), (230.0, 350.0)), ((230.0, 350.0), (40.0, 80.0))])
@pytest.mark.parametrize('n', [7001, 90001])
def test_band1_alone_is_band1_of_both_bands(bands, n):
    """The localizer's band-1-only SAWP equals band 1 of `sawp_curves` bit for bit, whichever band
    sets the FFT length and the blocks' margins (the lower one; n = 90001 runs in blocks)."""
    config = DetectorConfig(band1_hz=bands[0], band2_hz=bands[1])
    x = window(n=n, seed=7)
    np.testing.assert_array_equal(sawp_band1(x, FS_HZ, config), sawp_curves(x, FS_HZ, config)[0])


@pytest.mark.parametrize('block', [4096, 10000, 33333])
def test_blocked_result_does_not_depend_on_cut(block):
    rec = np.concatenate([window(n=40000, seed=k, impact_s=0.3 + 0.4 * k / 5) for k in range(5)])
    one = sawp.sawp_fast(rec, FS_HZ, BANDS, CFG.dj)
    cut = sawp.sawp_blocked(rec, FS_HZ, BANDS, CFG.dj, block_samples=block)
    for i in range(2):
        assert np.abs(cut[i] - one[i]).max() / one[i].max() < 1e-4
    # and against the full-rate reference of the whole recording
    ref = sawp.sawp_reference(rec, FS_HZ, BANDS, CFG.dj)
    assert np.abs(cut - ref).max() / ref.max() < 5e-3


def test_sawp_of_a_sinusoid_recovers_its_variance():
    """T&C eq. 14: scale-averaging over all scales gives the variance (A^2/2), to a few %."""
    n, a = 25600, 3.0
    t = np.arange(n) / FS_HZ
    x = a * np.sin(2 * np.pi * 300.0 * t)
    full = sawp.sawp_reference(x, FS_HZ, [(40.0, 5000.0)], 1 / 12)[0]
    mid = full[n // 4: 3 * n // 4]
    assert mid.mean() == pytest.approx(a ** 2 / 2, rel=0.05)
    # the 300 Hz tone is in band 1, hardly in band 2
    b1, b2 = sawp_curves(x, FS_HZ)
    assert b1[n // 2] > 20 * b2[n // 2]


def test_global_wavelet_power_peaks_at_the_tone():
    f = cwt.band_frequencies_hz(150.0, 1500.0, 1 / 12)
    x = np.sin(2 * np.pi * 550.0 * np.arange(25600) / FS_HZ)
    gwps = cwt.global_wavelet_power(cwt.cwt(x, FS_HZ, cwt.frequency_to_scale_s(f)))
    assert abs(np.log2(f[np.argmax(gwps)] / 550.0)) <= 1 / 12


def test_wavelet_power_spectrum_for_pictures(passage):
    freqs, cols, power = cwt.wavelet_power_spectrum(passage, FS_HZ, 150.0, 1500.0, CFG.dj)
    assert freqs.max() <= 1500 and freqs.min() >= 150
    assert power.shape == (freqs.size, cols.size) and cols[-1] < passage.size
    full = cwt.wavelet_power(cwt.cwt(passage, FS_HZ, cwt.frequency_to_scale_s(freqs)))[:, cols]
    assert np.abs(power - full).max() / full.max() < 1e-3


def test_cone_of_influence_grows_to_the_centre():
    coi = cwt.cone_of_influence_s(1001, FS_HZ)
    assert coi.shape == (1001,)
    assert np.argmax(coi) == 500 and coi[0] < coi[100] < coi[500]
    np.testing.assert_allclose(coi, coi[::-1])
    *_, pycwt_coi, _, _ = pycwt.cwt(np.random.default_rng(0).normal(size=1001), 1 / FS_HZ, freqs=np.array([300.0]))
    np.testing.assert_allclose(coi, pycwt_coi, rtol=1e-12)


@pytest.mark.parametrize('bad, fs, fragment', [
    (np.array([]), FS_HZ, 'empty'),
    (np.full(20000, np.nan), FS_HZ, 'NaN'),
    (np.zeros((100, 200)), FS_HZ, '1-D'),
    (np.zeros(100), FS_HZ, 'shorter than the longest wavelet'),
    (np.zeros(20000), 1000.0, 'below twice'),
    (np.zeros(20000), float('nan'), 'sample rate'),
    (np.array(['a'] * 20000), FS_HZ, 'real numbers'),
])
def test_bad_input_is_one_line_value_error(bad, fs, fragment):
    with pytest.raises(ValueError) as e:
        sawp_curves(bad, fs)
    assert fragment in str(e.value) and '\n' not in str(e.value)
