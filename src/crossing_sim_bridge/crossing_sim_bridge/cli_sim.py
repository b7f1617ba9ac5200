"""`crossing-sim`: synthesis tool. `crossing-sim passage ...` writes one passage (passage_tool);
`crossing-sim route ...` writes a whole route scenario to an MCAP bag (route_tool)."""
from __future__ import annotations

import argparse
import sys


def main(argv: list[str] | None = None) -> int:
    from . import passage_tool, route_tool

    parser = argparse.ArgumentParser(prog='crossing-sim', description=__doc__)
    sub = parser.add_subparsers(dest='command', required=True)
    passage_tool.add_parser(sub)   # each adds its sub-parser and sets func=run(args) -> int
    route_tool.add_parser(sub)
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ValueError, FileNotFoundError) as exc:
        print(f'crossing-sim: error: {exc}', file=sys.stderr)
        return 2


if __name__ == '__main__':
    sys.exit(main())
