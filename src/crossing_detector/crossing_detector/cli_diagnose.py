"""`crossing-diagnose`: assess one passage window offline (thesis 5.2.1, 5.3.3) with the same core
as the detector node.

    crossing-diagnose WINDOW.npy|.csv|.wav [--fs 25600] (--gamma G | --reference NOMINAL
        | --calibration FILE --crossing-type T --direction facing|trailing --wheel leading|rear
          --speed-kmh V) [--impact-index N] [--config DETECTOR.yaml] [--json] [--plot FILE.png]

Without any gamma source the window is analysed but reported "not calibrated". Without
--impact-index the impact is found by the localizer's landing rule (`assess.find_impact`), which
needs the window's speed and direction: given --speed-kmh and --direction it runs on a
constant-speed axis, else it takes the largest SAWP[230,350] crest. When the rule cannot tell
which crest is the landing, the window is reported LANDING AMBIGUOUS and a rule that does not fire
is "not assessed", never "no". Bad input gets a one-line error on stderr and exit status 2.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path
from typing import cast

import numpy as np
import yaml

from .assess import Assessment, DetectorConfig, assess_window, nominal_gamma
from .calibration import Calibration
from .impact_search import LandingAxis
from .sawp import require_gamma

DEFAULT_FS_HZ = 25600.0
PLOT_BAND_HZ = (150.0, 1500.0)        # thesis 5.3.2: the WPS pictures span 150-1500 Hz
AMBIGUOUS = 'LANDING AMBIGUOUS: another crest nearer the nose tip may be the landing'


def load_window(path: str, column: int | None = None) -> tuple[np.ndarray, float | None]:
    """(1-D ABA window [m/s^2], sample rate from the file or None). ValueError on bad files."""
    p = Path(path)
    suffix = p.suffix.lower()
    if not p.is_file():
        raise ValueError(f'{path}: no such file')
    fs = None
    try:
        if suffix == '.npy':
            data = np.load(p, allow_pickle=False)
        elif suffix == '.csv':
            data = _load_csv(p)
        elif suffix == '.wav':
            from scipy.io import wavfile
            rate, data = wavfile.read(p)
            fs = float(rate)
            if np.issubdtype(data.dtype, np.integer):
                raise ValueError(f'{path}: integer PCM WAV has no physical unit; store float samples in m/s^2')
        else:
            raise ValueError(f'{path}: unsupported file type {suffix!r} (use .npy, .csv or .wav)')
    except (OSError, EOFError) as e:
        raise ValueError(f'{path}: cannot read ({e})') from None
    except ValueError as e:
        msg = str(e).splitlines()[0] if str(e) else type(e).__name__
        raise ValueError(msg if msg.startswith(str(path)) else f'{path}: {msg}') from None
    data = np.asarray(data)
    if column is not None:
        if data.ndim != 2 or not -data.shape[1] <= column < data.shape[1]:
            raise ValueError(f'{path}: --column {column} does not exist in data of shape {data.shape}')
        data = data[:, column]
    elif data.ndim == 2 and data.shape[1] == 1:
        data = data[:, 0]
    elif data.ndim != 1:
        raise ValueError(f'{path}: expected one channel, got shape {data.shape} (choose one with --column)')
    if not np.issubdtype(data.dtype, np.number):
        raise ValueError(f'{path}: data are not numbers (dtype {data.dtype})')
    if np.iscomplexobj(data):
        raise ValueError(f'{path}: data are complex (dtype {data.dtype}); ABA samples are real m/s^2')
    return data.astype(np.float64), fs


def _load_csv(p: Path) -> np.ndarray:
    lines = [ln for ln in p.read_text().splitlines() if ln.strip() and not ln.lstrip().startswith('#')]
    if lines and not _is_numeric_row(lines[0]):
        lines = lines[1:]                 # header
    if not lines:
        return np.empty(0)
    rows = []
    for i, ln in enumerate(lines):
        try:
            rows.append([float(v) for v in ln.replace(';', ',').split(',')])
        except ValueError:
            raise ValueError(f'{p}: line {i + 1} is not numeric: {ln[:40]!r}') from None
    if len({len(r) for r in rows}) != 1:
        raise ValueError(f'{p}: rows have different numbers of columns')
    return np.array(rows)


def _is_numeric_row(line: str) -> bool:
    try:
        [float(v) for v in line.replace(';', ',').split(',')]
        return True
    except ValueError:
        return False


def _config(args) -> DetectorConfig:
    if args.config is None:
        return DetectorConfig()
    try:
        data = yaml.safe_load(Path(args.config).read_text())
    except (OSError, yaml.YAMLError) as e:
        raise ValueError(f'{args.config}: cannot read detector configuration ({str(e).splitlines()[0]})') from None
    data = data or {}
    if isinstance(data, dict) and len(data) == 1:
        (node,) = data.values()
        if isinstance(node, dict) and isinstance(node.get('ros__parameters'), dict):   # a ROS params file
            names = set(DetectorConfig.__dataclass_fields__)
            data = {k: v for k, v in node['ros__parameters'].items() if k in names}
    return DetectorConfig.from_dict(data)


def landing_axis(args, n: int, fs: float) -> LandingAxis | None:
    """The constant-speed axis of an n-sample window from --speed-kmh and --direction, or None."""
    if args.speed_kmh is None or args.direction is None:
        return None
    return LandingAxis.constant_speed(n, fs, args.speed_kmh / 3.6, args.direction == 'facing')


def resolve_gamma(args, config: DetectorConfig, fs: float) -> tuple[float | None, str, DetectorConfig]:
    """(gamma, calibration state, config) from --gamma, --reference or --calibration."""
    sources = [n for n in ('gamma', 'reference', 'calibration') if getattr(args, n) is not None]
    if len(sources) > 1:
        raise ValueError(f'give only one of --gamma, --reference, --calibration (got {", ".join(sources)})')
    if args.gamma is not None:
        return require_gamma('--gamma', args.gamma), 'ok', config
    if args.reference is not None:
        nominal, ref_fs = load_window(args.reference)
        if ref_fs is not None and ref_fs != fs:
            raise ValueError(f'{args.reference}: sample rate {ref_fs:g} Hz differs from the window\'s {fs:g} Hz')
        return nominal_gamma(nominal, fs, config, axis=landing_axis(args, nominal.size, fs)), 'ok', config
    if args.calibration is not None:
        missing = [o for o, v in (('--crossing-type', args.crossing_type), ('--direction', args.direction),
                                  ('--wheel', args.wheel), ('--speed-kmh', args.speed_kmh)) if v is None]
        if missing:
            raise ValueError(f'--calibration needs {", ".join(missing)}')
        cal = Calibration.load(args.calibration)
        if args.config is None:
            config = cal.config
        cal.check_config(config)
        look = cal.lookup(args.crossing_type, args.direction, args.wheel, args.speed_kmh / 3.6)
        return look.gamma, look.state, config
    return None, 'missing', config


def plot(path: str, aba: np.ndarray, fs: float, a: Assessment, span_ms: float = 60.0) -> None:
    """Wavelet power spectrum and both SAWP curves with the thresholds, like thesis Fig. 5.10,
    over +-span_ms around the impact (the whole window if shorter)."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    from .cwt import cone_of_influence_s, wavelet_power_spectrum

    cfg = a.config
    t_ms = (np.arange(aba.size) - a.impact_index) / fs * 1e3
    freqs, cols, power = wavelet_power_spectrum(aba, fs, *PLOT_BAND_HZ, cfg.dj)
    lo, hi = max(t_ms[0], -span_ms), min(t_ms[-1], span_ms)
    shown = (t_ms[cols] >= lo) & (t_ms[cols] <= hi)
    fig, (ax0, ax1) = plt.subplots(2, 1, figsize=(9, 7), sharex=True, constrained_layout=True)
    mesh = ax0.pcolormesh(t_ms[cols][shown], freqs, power[:, shown], shading='nearest', cmap='jet')
    fig.colorbar(mesh, ax=ax0, label='|W|$^2$ [(m/s$^2$)$^2$]')
    coi_hz = 1.0 / cone_of_influence_s(aba.size, fs)
    ax0.fill_between(t_ms, np.minimum(coi_hz, freqs.max()), freqs.min(), where=coi_hz > freqs.min(),
                     color='w', alpha=0.35, label='cone of influence')
    for band in cfg.bands_hz:
        for f in band:
            ax0.axhline(f, color='w', lw=0.6, ls='--')
    ax0.set_yscale('log')
    ax0.set_ylim(freqs.min(), freqs.max())
    ax0.set_ylabel('Frequency [Hz]')
    ax0.set_title('Wavelet power spectrum (Morlet, $\\omega_0$=6)')
    unit = '' if a.calibrated else ' [(m/s$^2$)$^2$, raw: not calibrated]'
    b1, b2 = cfg.band1_hz, cfg.band2_hz
    ax1.plot(t_ms, a.sawp_band1, label=f'SAWP[{b1[0]:g},{b1[1]:g}]')
    ax1.plot(t_ms, a.sawp_band2, label=f'SAWP[{b2[0]:g},{b2[1]:g}]')
    if a.calibrated:
        ax1.axhline(cfg.type1_band1_threshold, color='C0', ls=':', label='type 1 band-1 threshold')
        ax1.axhline(cfg.type1_band2_threshold, color='C1', ls=':', label='type 1 band-2 threshold')
        ax1.axhline(cfg.type2_band2_threshold, color='C3', ls='--', label='type 2 threshold')
    ax1.axvline(0.0, color='k', lw=0.8)
    ax1.annotate('A (impact)', (0.0, a.sawp_band1_at_impact), textcoords='offset points', xytext=(5, 5))
    for i in a.type2_indices:
        ax1.plot(t_ms[i], a.sawp_band2[i], 'rv')
        ax1.annotate('B', (t_ms[i], a.sawp_band2[i]), textcoords='offset points', xytext=(5, 5))
    ax1.set_xlim(lo, hi)
    ax1.set_xlabel('Time from impact [ms]')
    ax1.set_ylabel('Normalized SAWP [-]' + unit)
    verdict = ('not calibrated' if not a.calibrated else
               f'type 1: {_verdict(a, a.type1_detected, "YES")} ({a.type1_severity:.2f}), '
               f'type 2: {_verdict(a, a.type2_detected, "YES")} ({a.type2_severity:.2f})')
    ax1.set_title(f'Scale-averaged wavelet power - {verdict}' + (f'\n{AMBIGUOUS}' if a.landing_ambiguous else ''))
    ax1.legend(loc='upper right', fontsize=8)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def _verdict(a: Assessment, detected: bool, yes: str) -> str:
    """One rule's verdict word: `yes`, "no", or "NOT ASSESSED" when the landing is ambiguous (a
    detection at the kept crest stands, its absence says nothing)."""
    return yes if detected else 'NOT ASSESSED' if a.landing_ambiguous else 'no'


def _text(a: Assessment, state: str) -> str:
    ambiguous = [AMBIGUOUS] if a.landing_ambiguous else []
    if not a.calibrated:
        return '\n'.join([f'impact index {a.impact_index}: NOT CALIBRATED (no gamma); raw SAWP at impact '
                          f'{a.raw_band1_at_impact:.4g} / {a.raw_band2_at_impact:.4g} (m/s^2)^2', *ambiguous])
    lines = [f'impact index {a.impact_index}, gamma {a.gamma:.4g} (m/s^2)^2'
             + (' [speed outside calibrated range: extrapolated]' if state == 'out_of_range' else ''),
             *ambiguous,
             f'SAWP band 1 at impact {a.sawp_band1_at_impact:.3f}, band 2 {a.sawp_band2_at_impact:.3f}',
             f'type 1 (uneven deformation wing rail/nose): {_verdict(a, a.type1_detected, "DETECTED")}'
             f' severity {a.type1_severity:.3f}',
             f'type 2 (local irregularity of the nose): {_verdict(a, a.type2_detected, "DETECTED")}'
             f' severity {a.type2_severity:.3f} positions {a.type2_indices}'
             + ''.join(f' ({(i - a.impact_index) / a.fs_hz * 1e3:+.1f} ms)' for i in a.type2_indices)]
    return '\n'.join(lines)


def json_safe(value, path: str = '') -> tuple[object, list[str]]:
    """`value` with every non-finite float replaced by None, and the paths of those replaced."""
    if isinstance(value, float):
        return (value, []) if math.isfinite(value) else (None, [path or '.'])
    if isinstance(value, dict):
        out, bad = {}, []
        for k, v in value.items():
            out[k], b = json_safe(v, f'{path}.{k}' if path else str(k))
            bad += b
        return out, bad
    if isinstance(value, (list, tuple)):
        items = [json_safe(v, f'{path}[{i}]') for i, v in enumerate(value)]
        return [v for v, _ in items], [p for _, b in items for p in b]
    return value, []


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog='crossing-diagnose', description=__doc__.split('\n\n')[0])
    p.add_argument('window', help='ABA window: .npy (1-D float, m/s^2), .csv (one column) or .wav (float)')
    p.add_argument('--fs', type=float, default=None, help=f'sample rate [Hz] (default {DEFAULT_FS_HZ:g}, '
                                                          'or the WAV header)')
    p.add_argument('--column', type=int, default=None, help='column of a multi-column CSV/WAV')
    p.add_argument('--gamma', type=float, default=None, help='nominal SAWP[230,350] at the impact [(m/s^2)^2]')
    p.add_argument('--reference', default=None, help='nominal window; gamma = its SAWP[230,350] at its impact')
    p.add_argument('--calibration', default=None, help='calibration file (crossing-calibrate)')
    p.add_argument('--crossing-type', default=None)
    p.add_argument('--direction', choices=('facing', 'trailing'), default=None,
                   help='with --speed-kmh: the impact is found by the landing rule (else the largest crest)')
    p.add_argument('--wheel', choices=('leading', 'rear'), default=None)
    p.add_argument('--speed-kmh', type=float, default=None,
                   help='speed over the window [km/h] (see --direction)')
    p.add_argument('--impact-index', type=int, default=None, help='impact sample (default: found, see --direction)')
    p.add_argument('--config', default=None,
                   help='detector parameters: a YAML mapping of DetectorConfig fields, or a ROS --params-file such as '
                   'config/detector.yaml')
    p.add_argument('--json', action='store_true', help='print one JSON object')
    p.add_argument('--plot', default=None, metavar='FILE.png', help='draw WPS and SAWP like thesis Fig. 5.10')
    p.add_argument('--plot-span-ms', type=float, default=60.0, help='plot +- this around the impact [ms]')
    return p


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        aba, file_fs = load_window(args.window, args.column)
        if args.fs is not None and file_fs is not None and args.fs != file_fs:
            raise ValueError(f'--fs {args.fs:g} disagrees with the file\'s sample rate {file_fs:g} Hz')
        fs = args.fs if args.fs is not None else (file_fs or DEFAULT_FS_HZ)
        config = _config(args)
        gamma, state, config = resolve_gamma(args, config, fs)
        result = assess_window(aba, fs, gamma, config, args.impact_index, landing_axis(args, aba.size, fs))
        if args.plot:
            folder = Path(args.plot).resolve().parent
            if not folder.is_dir():
                raise ValueError(f'--plot {args.plot}: folder {folder} does not exist')
            try:
                plot(args.plot, aba, fs, result, args.plot_span_ms)
            except OSError as e:
                raise ValueError(f'--plot {args.plot}: cannot write ({e.strerror or e})') from None
    except ValueError as e:
        print(f'crossing-diagnose: error: {e}', file=sys.stderr)
        return 2
    if args.json:
        d = result.to_dict()
        d['calibration_state'] = 'missing' if not result.calibrated else state
        d['gamma_source'] = next((f'{n}:{getattr(args, n)}' for n in ('gamma', 'reference', 'calibration')
                                  if getattr(args, n) is not None), None)
        d['window'] = str(args.window)
        safe, non_finite = json_safe(d)
        d = cast(dict, safe)   # json_safe keeps a dict a dict
        if non_finite:      # never a bare NaN: null, and the fields named
            d['non_finite'] = non_finite
        print(json.dumps(d, allow_nan=False))
        if non_finite:
            return 1
    else:
        print(_text(result, state))
    return 0


if __name__ == '__main__':
    sys.exit(main())
