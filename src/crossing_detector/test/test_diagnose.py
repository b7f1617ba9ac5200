"""`crossing-diagnose` as a user runs it: the console script on PATH, real files in and out."""
import json
import shutil
import subprocess

import numpy as np
import pytest
from scipy.io import wavfile

from crossing_detector import cli_diagnose
from crossing_detector.assess import DetectorConfig, assess_window, nominal_gamma
from crossing_detector.calibration import Calibration, ReferenceSample
from test_cwt_synth import FS_HZ, window
from test_impact_search import AFTER_RESPONSE_MPS, after_response_window, burst, noise

EXE = shutil.which('crossing-diagnose')
NOMINAL = dict(n=25600, impact_s=0.5, a1=50.0, a2=26.0)


def run(*args, cwd=None):
    """The installed console script, as a user runs it."""
    assert EXE, 'crossing-diagnose is not on PATH: source tools/env.sh after tools/setup.sh'
    return subprocess.run([EXE, *map(str, args)], capture_output=True, text=True, timeout=120, cwd=cwd)


@pytest.fixture
def run_here(capsys, monkeypatch):
    """Same entry point in this process (saves interpreter start-ups for the many error cases)."""
    def call(*args, cwd=None):
        if cwd is not None:
            monkeypatch.chdir(cwd)
        rc = cli_diagnose.main([str(a) for a in args])
        out, err = capsys.readouterr()
        return subprocess.CompletedProcess(args, rc, out, err)
    return call


@pytest.fixture(scope='module')
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp('diag')
    nominal = window(**NOMINAL, seed=1)
    degraded = window(n=25600, impact_s=0.5, a1=90.0, a2=60.0, extra_delay_s=0.012, extra_amplitude=50.0, seed=2)
    np.save(d / 'nominal.npy', nominal)
    np.save(d / 'degraded.npy', degraded)
    np.savetxt(d / 'degraded.csv', degraded, header='aba_mps2', comments='')
    np.savetxt(d / 'two_cols.csv', np.c_[np.arange(degraded.size) / FS_HZ, degraded], delimiter=',')
    wavfile.write(d / 'degraded.wav', int(FS_HZ), degraded.astype(np.float32))
    return d, nominal, degraded


def json_of(proc):
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def test_json_with_reference_matches_the_core(files):
    d, nominal, degraded = files
    out = json_of(run(d / 'degraded.npy', '--reference', d / 'nominal.npy', '--json'))
    core = assess_window(degraded, FS_HZ, nominal_gamma(nominal, FS_HZ))
    assert out['impact_index'] == core.impact_index
    assert out['sawp_230_350_at_impact'] == pytest.approx(core.sawp_band1_at_impact, rel=1e-6)
    assert out['sawp_460_650_at_impact'] == pytest.approx(core.sawp_band2_at_impact, rel=1e-6)
    assert out['type1'] == {'detected': True, 'severity': pytest.approx(core.type1_severity, rel=1e-6)}
    assert out['type2']['detected'] and out['type2']['positions'] == core.type2_indices
    assert out['calibrated'] is True and out['calibration_state'] == 'ok'
    assert out['gamma_source'] == f"reference:{d / 'nominal.npy'}"
    assert out['parameters']['fs_hz'] == FS_HZ and out['parameters']['band1_hz'] == [230.0, 350.0]


@pytest.mark.parametrize('direction', ['facing', 'trailing'])
def test_speed_and_direction_place_the_impact_on_the_landing(direction, tmp_path, run_here):
    """At 4 m/s a nose-slope irregularity 0.12 m beyond the landing out-ranks it in band 1 (issue
    16): with --speed-kmh and --direction the window's impact is the landing, as the localizer
    finds it; without them the largest crest, the irregularity (the documented fallback)."""
    v, n = 4.0, int(0.4 * FS_HZ)
    land = n // 2
    irreg = land + (1 if direction == 'facing' else -1) * int(0.12 / v * FS_HZ)
    np.save(tmp_path / 'w.npy', burst(n, land, 60.0) + burst(n, irreg, 180.0) + noise(n, 5, 0.2))
    found = json_of(run_here(tmp_path / 'w.npy', '--speed-kmh', v * 3.6, '--direction', direction, '--json'))
    assert abs(found['impact_index'] - land) <= 0.0005 * FS_HZ
    bare = json_of(run_here(tmp_path / 'w.npy', '--json'))
    assert abs(bare['impact_index'] - irreg) <= 0.002 * FS_HZ
    assert run_here(tmp_path / 'w.npy', '--speed-kmh', 0, '--direction', direction).returncode == 2


def test_an_ambiguous_landing_is_never_reported_healthy(tmp_path, run_here, monkeypatch):
    """A crest after the landing with a pulse neither clearly its own impact nor ringing (i16p):
    with speed and direction the landing is ambiguous, and the executable says so in its text,
    JSON and plot; a rule that does not fire is "NOT ASSESSED", not "no". The same window with a
    clear impact of its own is assessed, and an ambiguous window is no --reference."""
    trailing = ['--speed-kmh', AFTER_RESPONSE_MPS * 3.6, '--direction', 'trailing']
    for name, share in (('ambiguous', 0.75), ('clear', 1.0)):
        np.save(tmp_path / f'{name}.npy', after_response_window(share)[0])
    # a gamma 10x the window's own: nothing detected, so only the flag tells the two apart
    gamma = 10.0 * json_of(run_here(tmp_path / 'ambiguous.npy', *trailing, '--json'))['raw_sawp_230_350_at_impact']
    text = run(tmp_path / 'ambiguous.npy', *trailing, '--gamma', gamma)
    assert text.returncode == 0, text.stderr
    assert 'LANDING AMBIGUOUS' in text.stdout and text.stdout.count('NOT ASSESSED') == 2
    assert '): no' not in text.stdout
    out = json_of(run(tmp_path / 'ambiguous.npy', *trailing, '--gamma', gamma, '--json'))
    assert out['landing_ambiguous'] is True and not out['type1']['detected']
    clear = run_here(tmp_path / 'clear.npy', *trailing, '--gamma', gamma)
    assert 'AMBIGUOUS' not in clear.stdout and clear.stdout.count('): no') == 2
    clear_json = json_of(run_here(tmp_path / 'clear.npy', *trailing, '--gamma', gamma, '--json'))
    given = json_of(run_here(tmp_path / 'ambiguous.npy', '--impact-index', out['impact_index'], '--gamma', gamma,
                             '--json'))
    assert clear_json['landing_ambiguous'] is False and given['landing_ambiguous'] is False
    import matplotlib.pyplot as plt
    figures: list = []
    monkeypatch.setattr(plt, 'close', figures.append)     # keep the figure to read its titles
    drawn = run_here(tmp_path / 'ambiguous.npy', *trailing, '--gamma', gamma, '--plot', tmp_path / 'a.png')
    assert drawn.returncode == 0, drawn.stderr
    assert any('LANDING AMBIGUOUS' in ax.get_title() for ax in figures[0].axes)
    ref = run_here(tmp_path / 'clear.npy', '--reference', tmp_path / 'ambiguous.npy', *trailing)
    assert ref.returncode == 2 and 'ambiguous' in ref.stderr and ref.stdout == ''


def test_reference_against_itself_is_one_and_healthy(files):
    d, *_ = files
    out = json_of(run(d / 'nominal.npy', '--reference', d / 'nominal.npy', '--json'))
    assert out['sawp_230_350_at_impact'] == pytest.approx(1.0, rel=1e-6)
    assert not out['type1']['detected'] and not out['type2']['detected']


def test_csv_and_wav_give_the_npy_result(files, run_here):
    d, nominal, _ = files
    g = nominal_gamma(nominal, FS_HZ)
    ref = json_of(run_here(d / 'degraded.npy', '--gamma', g, '--json'))
    for f, extra in (('degraded.csv', []), ('degraded.wav', []), ('two_cols.csv', ['--column', '1'])):
        out = json_of(run_here(d / f, '--gamma', g, '--json', *extra))
        assert out['impact_index'] == ref['impact_index'], f
        assert out['sawp_460_650_at_impact'] == pytest.approx(ref['sawp_460_650_at_impact'], rel=1e-5), f
        assert out['type2']['positions'] == ref['type2']['positions'], f


def test_calibration_file_with_speed(files, tmp_path, run_here):
    d, nominal, _ = files
    g = nominal_gamma(nominal, FS_HZ)
    cal = Calibration.fit([ReferenceSample('54E1-1:9', 'facing', 'rear', v / 3.6, g * (v / 30.0) ** 1.8)
                           for v in (26.0, 30.0, 34.0)], DetectorConfig())
    cal.save(tmp_path / 'cal.yaml')
    def common(direction='facing'):
        return ['--calibration', tmp_path / 'cal.yaml', '--crossing-type', '54E1-1:9', '--direction', direction,
                '--wheel', 'rear', '--json']
    out = json_of(run(d / 'nominal.npy', *common(), '--speed-kmh', 30.0))
    assert out['calibration_state'] == 'ok' and out['gamma'] == pytest.approx(g, rel=1e-6)
    assert out['sawp_230_350_at_impact'] == pytest.approx(1.0, rel=1e-4)
    far = json_of(run(d / 'nominal.npy', *common(), '--speed-kmh', 60.0))
    assert far['calibration_state'] == 'out_of_range' and far['gamma'] > g
    other = json_of(run_here(d / 'nominal.npy', *common('trailing'), '--speed-kmh', 30.0))
    assert other['calibrated'] is False and other['calibration_state'] == 'missing'
    assert other['type1']['detected'] is False and other['sawp_230_350_at_impact'] is None
    missing_args = run_here(d / 'nominal.npy', '--calibration', tmp_path / 'cal.yaml')
    assert missing_args.returncode != 0 and '--crossing-type' in missing_args.stderr


def test_no_gamma_is_not_calibrated_text(files, run_here):
    d, *_ = files
    p = run_here(d / 'degraded.npy')
    assert p.returncode == 0 and 'NOT CALIBRATED' in p.stdout and 'DETECTED' not in p.stdout


def test_impact_index_option(files, run_here):
    d, *_ = files
    out = json_of(run_here(d / 'degraded.npy', '--gamma', 100.0, '--impact-index', 3000, '--json'))
    assert out['impact_index'] == 3000 and not out['type1']['detected']


def test_plot_is_a_png_like_figure_5_10(files, tmp_path):
    import matplotlib.image as mpimg
    d, *_ = files
    png = tmp_path / 'fig.png'
    p = run(d / 'degraded.npy', '--reference', d / 'nominal.npy', '--plot', png)
    assert p.returncode == 0, p.stderr
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'
    img = mpimg.imread(png)
    assert img.shape[0] > 400 and img.shape[1] > 600
    assert img[..., :3].std() > 0.05                 # not a blank canvas


@pytest.mark.parametrize('make, args, fragment', [
    (lambda d: np.save(d / 'x.npy', np.array([])), [], 'empty'),
    (lambda d: np.save(d / 'x.npy', np.full(20000, np.nan)), [], 'NaN'),
    (lambda d: np.save(d / 'x.npy', np.zeros((3, 20000))), [], 'one channel'),
    (lambda d: np.save(d / 'x.npy', np.zeros(50)), [], 'shorter than the longest wavelet'),
    (lambda d: np.save(d / 'x.npy', np.zeros(20000)), ['--fs', '1000'], 'below twice'),
    (lambda d: np.save(d / 'x.npy', np.zeros(20000)), ['--gamma', '1', '--reference', 'x.npy'], 'only one'),
    (lambda d: np.save(d / 'x.npy', np.zeros(20000)), ['--gamma', '-1'], 'gamma'),
    (lambda d: (d / 'x.npy').write_text('not numpy'), [], 'x.npy'),
    (lambda d: None, [], 'no such file'),
])
def test_bad_input_one_line_error_nonzero_exit(tmp_path, run_here, make, args, fragment):
    make(tmp_path)
    p = run_here(tmp_path / 'x.npy', *args, cwd=tmp_path)
    assert p.returncode != 0
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and fragment in lines[0] and 'Traceback' not in p.stderr
    assert p.stdout == ''


def test_installed_script_exits_non_zero_with_one_line(tmp_path):
    np.save(tmp_path / 'short.npy', np.zeros(50))
    p = run(tmp_path / 'short.npy')
    assert p.returncode == 2 and p.stdout == ''
    assert p.stderr.count('\n') == 1 and p.stderr.startswith('crossing-diagnose: error:')


def test_bad_csv_and_wav(tmp_path, run_here):
    run = run_here
    (tmp_path / 'x.csv').write_text('a\n1.0\nfoo\n')
    p = run(tmp_path / 'x.csv')
    assert p.returncode != 0 and len(p.stderr.strip().splitlines()) == 1
    wavfile.write(tmp_path / 'i.wav', 25600, np.zeros(20000, dtype=np.int16))
    p = run(tmp_path / 'i.wav')
    assert p.returncode != 0 and 'integer PCM' in p.stderr
    wavfile.write(tmp_path / 'f.wav', 25600, np.zeros(20000, dtype=np.float32))
    p = run(tmp_path / 'f.wav', '--fs', 20000)
    assert p.returncode != 0 and 'disagrees' in p.stderr
