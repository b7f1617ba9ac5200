"""Import external FE output (the user's own LS-DYNA / Abaqus / ... run) as a passage at 25.6 kHz.

Two formats:

CSV with a metadata header (lines `# key: value`, then one header row, then data):
    # source: my LS-DYNA crossing model run 12
    # node: 100234
    # units: m/s^2            (m/s^2 | mm/s^2 | g | mm/ms^2 | m/ms^2)
    # axis: z                 (which axis of the model the column is)
    # sign: +1                (+1: column is upward positive; -1: downward positive)
    # sample_rate_hz: 51200   (optional when a time_s column is present)
    # speed_mps: 10.0         (optional)  direction: facing (optional)
    # impact_time_s: 0.0123   (optional)  nose_time_s: 0.0004 (optional)
    time_s,accel
    0.0,0.12
    ...
LS-DYNA ASCII `nodout`: parsed by fixed columns (node id in columns 0-8, x-disp 9-21, then
12-character fields; x/y/z acceleration in columns 82-94, 94-106, 106-118), rotation blocks
skipped. LS-DYNA has no units of its own and the vertical axis may be y or z, so the caller gives
`length_unit_m`, `time_unit_s`, `axis` and `sign`.

Both are resampled to 25.6 kHz with scipy.signal.resample_poly (polyphase FIR anti-aliasing).
FE output is point-sampled without an anti-alias filter, so content above the source Nyquist
frequency may already be folded into it; that cannot be undone here.
"""
from __future__ import annotations

import math
import re
from fractions import Fraction
from pathlib import Path

import numpy as np
import scipy.signal as ss

from .synthesis import DIRECTIONS, FS_HZ, PassageResult

UNITS_TO_MPS2 = {'m/s^2': 1.0, 'mm/s^2': 1e-3, 'g': 9.80665, 'mm/ms^2': 1e3, 'm/ms^2': 1e6}
_NODOUT_HEADER = 'n o d a l   p r i n t   o u t   f o r   t i m e  s t e p'
_TIME_RE = re.compile(r'at\s+time\s+([-+0-9.EeDd]+)')
_ACCEL_COLS = {'x': (82, 94), 'y': (94, 106), 'z': (106, 118)}


def resample_to_output(x: np.ndarray, fs_in_hz: float, fs_out_hz: float = FS_HZ) -> np.ndarray:
    """Anti-aliased rational resampling (the ratio is approximated to 1 part in 10^5)."""
    if not fs_in_hz > 0:
        raise ValueError(f'sample rate must be positive, got {fs_in_hz}')
    ratio = Fraction(fs_out_hz / fs_in_hz).limit_denominator(2000)
    if abs(float(ratio) - fs_out_hz / fs_in_hz) > 1e-5 * fs_out_hz / fs_in_hz:
        raise ValueError(f'cannot resample {fs_in_hz} Hz to {fs_out_hz} Hz by a small rational ratio; '
                         'resample the source to a round rate first')
    if ratio == 1:
        return np.asarray(x, dtype=float)
    return ss.resample_poly(np.asarray(x, dtype=float), ratio.numerator, ratio.denominator)


def uniform_rate_hz(t_s: np.ndarray) -> float:
    """Sample rate of a time column; raises unless the steps are uniform within 1 %."""
    t = np.asarray(t_s, dtype=float)
    if t.size < 2:
        raise ValueError('need at least two time steps')
    dt = np.diff(t)
    if np.any(dt <= 0):
        raise ValueError('time steps must be strictly increasing')
    mean = (t[-1] - t[0]) / (t.size - 1)
    if np.max(np.abs(dt - mean)) > 0.01 * mean:
        raise ValueError('time steps are not uniform (within 1 %); export at a fixed output interval')
    return 1.0 / mean


def _result(aba_mps2: np.ndarray, fs_in: float, meta: dict, t0_s: float) -> PassageResult:
    aba = resample_to_output(aba_mps2, fs_in).astype(np.float32)
    n = aba.size
    speed = float(meta.get('speed_mps', 'nan'))
    direction = str(meta.get('direction', 'facing'))
    if direction not in DIRECTIONS:
        raise ValueError(f'direction must be facing or trailing, got {direction!r}')

    def index_of(key: str) -> int | None:
        if key not in meta:
            return None
        i = int(round((float(meta[key]) - t0_s) * FS_HZ))
        if not 0 <= i < n:
            raise ValueError(f'{key} = {meta[key]} s lies outside the record')
        return i

    impact = index_of('impact_time_s')
    if impact is None:
        impact = int(np.argmax(np.abs(aba)))         # no truth given: the largest acceleration
    nose = index_of('nose_time_s')
    t = np.arange(n) / FS_HZ
    pos = (t - t[nose]) * speed if nose is not None and math.isfinite(speed) else np.full(n, np.nan)
    return PassageResult(
        fs_hz=FS_HZ, aba_mps2=aba, contact_force_n=np.full(n, np.nan, dtype=np.float32),
        wheel_position_m=pos, impact_index=impact, nose_index=-1 if nose is None else nose,
        peak_force_n=math.nan, static_load_n=math.nan, state=str(meta.get('state', 'external')),
        speed_mps=speed, direction=direction,
        impact_position_m=float(pos[impact]) if np.isfinite(pos[impact]) else math.nan)


def read_csv(path: str | Path) -> PassageResult:
    """Import a CSV with the metadata header described in the module docstring."""
    path = Path(path)
    meta: dict[str, str] = {}
    header: list[str] | None = None
    rows: list[list[float]] = []
    for lineno, raw in enumerate(path.read_text().splitlines(), start=1):
        line = raw.strip()
        if not line:
            continue
        if line.startswith('#'):
            if ':' in line:
                k, v = line[1:].split(':', 1)
                meta[k.strip().lower()] = v.split('(')[0].strip()
            continue
        if header is None:
            header = [h.strip() for h in line.split(',')]
            continue
        try:
            rows.append([float(v) for v in line.split(',')])
        except ValueError as exc:
            raise ValueError(f'{path}:{lineno}: not a number row: {raw!r}') from exc
    for key in ('units', 'axis', 'sign', 'source', 'node'):
        if key not in meta:
            raise ValueError(f'{path}: metadata "# {key}: ..." is missing')
    if header is None or 'accel' not in header:
        raise ValueError(f'{path}: the header row must name an "accel" column')
    data = np.array(rows, dtype=float)
    if data.ndim != 2 or data.shape[0] < 8 or data.shape[1] != len(header):
        raise ValueError(f'{path}: need at least 8 data rows of {len(header)} columns')
    if not np.all(np.isfinite(data)):
        raise ValueError(f'{path}: non-finite values in the data')
    units = meta['units']
    if units not in UNITS_TO_MPS2:
        raise ValueError(f'{path}: units {units!r} unknown; use one of {sorted(UNITS_TO_MPS2)}')
    sign = _sign(meta['sign'], path)
    if 'time_s' in header:
        t = data[:, header.index('time_s')]
        fs = uniform_rate_hz(t)
        if 'sample_rate_hz' in meta and abs(float(meta['sample_rate_hz']) - fs) > 0.01 * fs:
            raise ValueError(f'{path}: sample_rate_hz {meta["sample_rate_hz"]} disagrees with time_s ({fs:.1f} Hz)')
        t0 = float(t[0])
    elif 'sample_rate_hz' in meta:
        fs, t0 = float(meta['sample_rate_hz']), 0.0
    else:
        raise ValueError(f'{path}: give "# sample_rate_hz: ..." or a time_s column')
    aba = sign * UNITS_TO_MPS2[units] * data[:, header.index('accel')]
    return _result(aba, fs, meta, t0)


def _sign(value, where) -> float:
    try:
        s = float(value)
    except (TypeError, ValueError):
        s = 0.0
    if s not in (1.0, -1.0):
        raise ValueError(f'{where}: sign must be +1 or -1, got {value!r}')
    return s


def parse_nodout(path: str | Path) -> tuple[np.ndarray, dict[int, np.ndarray]]:
    """Times and per-node acceleration rows (n_steps, 3) [model units] from an ASCII nodout."""
    path = Path(path)
    times: list[float] = []
    per_node: dict[int, list] = {}
    in_translation = False
    for lineno, line in enumerate(path.read_text(errors='replace').splitlines(), start=1):
        if _NODOUT_HEADER in line:
            m = _TIME_RE.search(line)
            if m is None:
                raise ValueError(f'{path}:{lineno}: time step header without "( at time ... )"')
            t_step = float(m.group(1).replace('D', 'E').replace('d', 'e'))
            if not times or t_step != times[-1]:     # the rotation block repeats its step header
                times.append(t_step)
            in_translation = False
            continue
        stripped = line.strip()
        if stripped.startswith('nodal point'):
            in_translation = 'x-disp' in stripped      # rotation blocks ("x-rot") are skipped
            continue
        if not in_translation or not stripped:
            continue
        node_field = line[0:9].strip()
        if not node_field.lstrip('-').isdigit():
            in_translation = False                     # end of the block
            continue
        if len(line.rstrip()) < 118:
            raise ValueError(f'{path}:{lineno}: row too short for fixed-width nodout columns')
        try:
            acc = [float(line[a:b]) for a, b in (_ACCEL_COLS['x'], _ACCEL_COLS['y'], _ACCEL_COLS['z'])]
        except ValueError as exc:
            raise ValueError(f'{path}:{lineno}: bad number in acceleration columns') from exc
        rows = per_node.setdefault(int(node_field), [])
        rows.append((len(times) - 1, acc))
    if not times:
        raise ValueError(f'{path}: no "nodal print out for time step" blocks found')
    t = np.array(times)
    out = {}
    for node, rows in per_node.items():
        steps = [r[0] for r in rows]
        if steps != list(range(len(times))):
            raise ValueError(f'{path}: node {node} is missing in some time steps')
        out[node] = np.array([r[1] for r in rows], dtype=float)
    return t, out


def read_nodout(path: str | Path, node: int, axis: str, length_unit_m: float, time_unit_s: float,
                sign: float = 1.0, **meta) -> PassageResult:
    """Import one node's acceleration along `axis` ('x'|'y'|'z') from an LS-DYNA ASCII nodout.

    length_unit_m / time_unit_s: the model's units (mm and ms: 1e-3 and 1e-3, giving 1000 m/s^2 per
    unit). sign +1 if that axis points up. Extra keyword metadata (speed_mps, direction,
    impact_time_s, nose_time_s in model time units converted to seconds) as in the CSV header."""
    if axis not in _ACCEL_COLS:
        raise ValueError(f'axis must be x, y or z, got {axis!r}')
    if not (length_unit_m > 0 and time_unit_s > 0):
        raise ValueError('length_unit_m and time_unit_s must be positive')
    s = _sign(sign, 'sign')
    t, nodes = parse_nodout(path)
    if node not in nodes:
        raise ValueError(f'node {node} not in {path} (nodes: {sorted(nodes)[:20]})')
    t_s = t * time_unit_s
    fs = uniform_rate_hz(t_s)
    aba = s * nodes[node][:, 'xyz'.index(axis)] * (length_unit_m / time_unit_s ** 2)
    return _result(aba, fs, meta, float(t_s[0]))
