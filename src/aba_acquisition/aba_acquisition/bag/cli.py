"""`python -m aba_acquisition.bag info [--verify] BAG...` | `repair BAG OUT`.

Exit codes: 0 done; 1 done, but damaged chunks were found (`info --verify`) or skipped (`repair`),
each said on stderr with its counts; 2 error (one line on stderr).
"""
from __future__ import annotations

import sys
from typing import Sequence

from .info import bag_info, repair


def main(argv: Sequence[str] | None = None) -> int:
    """`python -m aba_acquisition.bag info BAG...` | `repair BAG OUT`."""
    import argparse
    ap = argparse.ArgumentParser(prog='python -m aba_acquisition.bag', description='inspect or repair a bag')
    sub = ap.add_subparsers(dest='command', required=True)
    info = sub.add_parser('info', help='topics, counts, time span, run metadata')
    info.add_argument('bag', nargs='+')
    info.add_argument('--verify', action='store_true', help='read and check every chunk (slow on big bags)')
    rep = sub.add_parser('repair', help='rewrite a truncated or damaged bag into a complete one')
    rep.add_argument('bag')
    rep.add_argument('output', help='new bag directory (or NAME.mcap)')
    args = ap.parse_args(argv)
    try:
        if args.command == 'info':
            result = bag_info(args.bag[0] if len(args.bag) == 1 else args.bag, verify=args.verify)
        else:
            result = repair(args.bag, args.output)
    except (OSError, ValueError) as exc:
        print(f'error: {exc}', file=sys.stderr)
        return 2
    print(result.summary())
    for damage in result.damage:
        print(f'warning: {damage.describe()}', file=sys.stderr)
    return 1 if any(d.corrupt for d in result.damage) else 0
