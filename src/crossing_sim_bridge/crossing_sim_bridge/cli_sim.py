"""`crossing-sim`: synthesis tool. `crossing-sim passage ...` writes one passage (cli_sim_passage);
`crossing-sim route ...` writes a whole route scenario to an MCAP bag (cli_sim_route)."""
from __future__ import annotations

import argparse
import sys


def main(argv: list[str] | None = None) -> int:
    from . import cli_sim_passage, cli_sim_route

    parser = argparse.ArgumentParser(prog='crossing-sim', description=__doc__)
    sub = parser.add_subparsers(dest='command', required=True)
    cli_sim_passage.add_parser(sub)   # each adds its sub-parser and sets func=run(args) -> int
    cli_sim_route.add_parser(sub)
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except (ValueError, FileNotFoundError) as exc:
        print(f'crossing-sim: error: {exc}', file=sys.stderr)
        return 2


if __name__ == '__main__':
    sys.exit(main())
