"""`crossing-sim passage`: synthesize one passage and write FILE.npy (float32 vertical ABA,
25.6 kHz, m/s^2) and FILE.json (truth: sample rate, impact and nose-tip sample indices, peak
contact force and static load, state, speed, direction)."""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from .synthesis import DIRECTIONS, STATES, load_params_file, synthesize_passage


def add_parser(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser('passage', help='synthesize one wheel passage over a crossing',
                              description=__doc__)
    p.add_argument('--state', required=True, choices=STATES)
    p.add_argument('--speed-kmh', required=True, type=float)
    p.add_argument('--direction', required=True, choices=DIRECTIONS)
    p.add_argument('--out', required=True, type=Path, help='output .npy (the .json goes beside it)')
    p.add_argument('--params', type=Path, default=None,
                   help='YAML overriding model parameters (layout of config/fe_model.yaml)')
    p.add_argument('--before-m', type=float, default=2.0, help='rolling distance before the nose tip')
    p.add_argument('--after-m', type=float, default=2.0, help='rolling distance after the nose tip')
    p.add_argument('--force', action='store_true', help='also write FILE_force.npy (contact force, N)')
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    if args.out.suffix != '.npy':
        raise ValueError(f'--out must end in .npy, got {args.out}')
    if not args.speed_kmh > 0:
        raise ValueError(f'--speed-kmh must be positive, got {args.speed_kmh}')
    params = load_params_file(args.params) if args.params else None
    r = synthesize_passage(args.state, args.speed_kmh / 3.6, args.direction, params,
                           before_m=args.before_m, after_m=args.after_m)
    args.out.parent.mkdir(parents=True, exist_ok=True)
    np.save(args.out, r.aba_mps2.astype(np.float32))
    truth = r.truth()
    if args.params:
        truth['params_file'] = str(args.params)
    if args.force:
        force_path = args.out.with_name(args.out.stem + '_force.npy')
        np.save(force_path, r.contact_force_n.astype(np.float32))
        truth['force_file'] = force_path.name
    args.out.with_suffix('.json').write_text(json.dumps(truth, indent=2) + '\n')
    print(f'{args.out}: {r.aba_mps2.size} samples at {r.fs_hz:.0f} Hz, impact at sample '
          f'{r.impact_index} ({r.impact_position_m:+.3f} m), peak contact force '
          f'{r.peak_force_n / 1e3:.1f} kN')
    return 0
