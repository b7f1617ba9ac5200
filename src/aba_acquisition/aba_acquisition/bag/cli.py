"""`python -m aba_acquisition.bag info BAG...` | `repair BAG OUT`."""
from __future__ import annotations

from typing import Sequence

from .info import bag_info, repair


def main(argv: Sequence[str] | None = None) -> int:
    """`python -m aba_acquisition.bag info BAG...` | `repair BAG OUT`."""
    import argparse
    ap = argparse.ArgumentParser(prog='python -m aba_acquisition.bag', description='inspect or repair a bag')
    sub = ap.add_subparsers(dest='command', required=True)
    sub.add_parser('info', help='topics, counts, time span, run metadata').add_argument('bag', nargs='+')
    rep = sub.add_parser('repair', help='rewrite a truncated bag into a complete one')
    rep.add_argument('bag')
    rep.add_argument('output', help='new bag directory (or NAME.mcap)')
    args = ap.parse_args(argv)
    try:
        if args.command == 'info':
            print(bag_info(args.bag[0] if len(args.bag) == 1 else args.bag).summary())
        else:
            print(repair(args.bag, args.output).summary())
    except (FileNotFoundError, FileExistsError, ValueError) as exc:
        print(f'error: {exc}')
        return 2
    return 0
