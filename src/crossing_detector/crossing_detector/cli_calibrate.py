"""`crossing-calibrate`: build the calibration file (gamma per crossing type, direction and wheel,
with its speed model; thesis eq. 5.3) from passages over NOMINAL crossings.

Sources, any mix:
  --bag BAG ...      recorded bags: every complete `crossings/passage` message (optionally only
                     of the crossings named by --crossing-id); incomplete passages are skipped
  --truth FILE ...   FE output as `crossing-sim passage` writes it (FILE.npy ABA window + FILE.json
                     with fs_hz, impact_index, state, speed_mps, direction); the JSON may also give
                     crossing_type and wheel, else --crossing-type / --wheel apply. A truth file
                     whose state is not "nominal" is refused: gamma must come from nominal passages.

gamma of one passage is the raw SAWP[band1] at its impact (`assess.nominal_gamma`), computed with
the detector configuration of --config (a detector_node parameter YAML or a plain mapping of
`DetectorConfig` fields; default the thesis values), which is stored in the file.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Iterable, Iterator

import numpy as np
import yaml

from aba_acquisition.params import load_node_params

from .assess import DetectorConfig, nominal_reference
from .calibration import DEFAULT_SPEED_TOLERANCE, Calibration, ReferenceSample
from .evaluation import detector_settings

NODE_NAME = 'detector_node'


def load_detector_config(path: str | None) -> DetectorConfig:
    """DetectorConfig from a ROS 2 params YAML (its detector_node section) or a plain mapping;
    defaults when None."""
    if not path:
        return DetectorConfig()
    params = load_node_params(path, NODE_NAME)
    if not params:   # a plain mapping of detector settings
        data = yaml.safe_load(Path(path).read_text()) or {}
        if not isinstance(data, dict):
            raise ValueError(f'{path}: expected a mapping of detector parameters')
        params = data
    return detector_settings(params)[0]


def truth_sample(npy_path: str, config: DetectorConfig, crossing_type: str, wheel: str) -> ReferenceSample:
    """One reference from a `crossing-sim passage` output pair FILE.npy + FILE.json."""
    npy = Path(npy_path)
    meta_path = npy.with_suffix('.json')
    if not meta_path.exists():
        raise FileNotFoundError(f'{meta_path} (truth JSON beside {npy}) does not exist')
    meta = json.loads(meta_path.read_text())
    missing = [k for k in ('fs_hz', 'impact_index', 'state', 'speed_mps', 'direction') if k not in meta]
    if missing:
        raise ValueError(f'{meta_path}: missing {missing}')
    if meta['state'] != 'nominal':
        raise ValueError(f'{meta_path}: state {meta["state"]!r}; calibrate from nominal passages only')
    ctype = meta.get('crossing_type') or crossing_type
    if not ctype:
        raise ValueError(f'{meta_path}: no crossing_type in the JSON; give --crossing-type')
    aba = np.load(npy)
    gamma, band2 = nominal_reference(aba, float(meta['fs_hz']), config, int(meta['impact_index']))
    return ReferenceSample(ctype, meta['direction'], meta.get('wheel') or wheel, float(meta['speed_mps']), gamma,
                           band2)


def bag_samples(bags: Iterable[str], config: DetectorConfig, crossing_ids: set[str],
                skipped: list[str]) -> Iterator[ReferenceSample]:
    """References from the complete passages of the bags; what was left out goes to `skipped`."""
    from .recorded_passages import read_passages
    for p in read_passages(list(bags)):
        if crossing_ids and p.crossing_id not in crossing_ids:
            continue
        if not p.complete:
            skipped.append(f'{p.crossing_id} {p.channel_name} at {p.stamp_ns}: incomplete ({", ".join(p.flags)})')
            continue
        gamma, band2 = nominal_reference(p.aba, p.sample_rate_hz, config, p.impact_index)
        yield ReferenceSample(p.crossing_type, p.direction, p.wheel, p.speed_mps, gamma, band2)


def _opt(v: float | None, width: int) -> str:
    return f'{"-":>{width}}' if v is None else f'{v:{width}.3f}'


def summary(cal: Calibration) -> str:
    lines = [f'{"crossing type":14} {"direction":9} {"wheel":7} {"n":>3} {"speed range m/s":>16} '
             f'{"gamma_ref":>10} {"v_ref":>6} {"exponent":>8} {"log rms":>7} {"b2 ratio":>8} {"b2 rms":>6}']
    for (ctype, direction, wheel), m in sorted(cal.models.items()):
        lines.append(f'{ctype:14} {direction:9} {wheel:7} {m.n_references:3d} '
                     f'{m.speed_min_mps:7.1f}-{m.speed_max_mps:<8.1f} {m.gamma_ref:10.4g} {m.speed_ref_mps:6.1f} '
                     f'{m.exponent:8.2f} {m.log_rms:7.3f} {_opt(m.band2_ratio, 8)} {_opt(m.band2_log_rms, 6)}')
    return '\n'.join(lines)


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog='crossing-calibrate', description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument('--bag', nargs='+', action='extend', default=[],
                    help='bags (files or rosbag2 directories) of nominal passages')
    ap.add_argument('--truth', nargs='+', action='extend', default=[],
                    help='FE passages FILE.npy (with FILE.json beside)')
    ap.add_argument('--crossing-id', nargs='+', action='extend', default=[],
                    help='use only the bag passages of these crossings')
    ap.add_argument('--crossing-type', default='', help='crossing type of truth files whose JSON has none')
    ap.add_argument('--wheel', default='leading', choices=['leading', 'rear'],
                    help='wheel of truth files whose JSON has none (default leading)')
    ap.add_argument('--config', default=None, help='detector parameters YAML (default: thesis values)')
    ap.add_argument('--speed-tolerance', type=float, default=DEFAULT_SPEED_TOLERANCE,
                    help='relative widening of the calibrated speed range (default %(default)s)')
    ap.add_argument('--out', required=True, help='calibration YAML to write')
    return ap


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if not args.bag and not args.truth:
        print('crossing-calibrate: error: give --bag and/or --truth', file=sys.stderr)
        return 2
    skipped: list[str] = []
    try:
        config = load_detector_config(args.config)
        samples = [truth_sample(t, config, args.crossing_type, args.wheel) for t in args.truth]
        samples += list(bag_samples(args.bag, config, set(args.crossing_id), skipped))
        cal = Calibration.fit(samples, config, args.speed_tolerance)
        cal.save(args.out)
    except (ValueError, FileNotFoundError) as exc:
        print(f'crossing-calibrate: error: {exc}', file=sys.stderr)
        return 2
    for s in skipped:
        print(f'skipped {s}', file=sys.stderr)
    print(summary(cal))
    print(f'{len(samples)} nominal passages -> {args.out}')
    return 0


if __name__ == '__main__':
    sys.exit(main())
