"""`crossing-report --db DB [--bag BAG ...] --out report.html`: the self-contained HTML health
report of the crossings in a health database; window figures (thesis Figure 5.10) come from the
`crossings/passage` messages of the bags (see `report`)."""
from __future__ import annotations

import argparse
import sqlite3
import sys
from pathlib import Path

from .health_db import parse_db_url
from .report import build_report


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog='crossing-report', description=__doc__)
    ap.add_argument('--db', required=True,
                    help='health store written by detector_node / crossing-batch / crossing-fleet '
                    '(SQLite path or postgresql://...)')
    ap.add_argument('--bag', nargs='+', action='extend', default=[],
                    help='bags (files or rosbag2 directories) with the passages')
    ap.add_argument('--out', required=True, help='HTML file to write')
    ap.add_argument('--crossing-id', nargs='+', action='extend', default=None, help='only these crossings')
    ap.add_argument('--title', default='Crossing health report')
    return ap


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        kind, target = parse_db_url(args.db)
        if kind == 'sqlite' and not Path(target).is_file():
            print(f'crossing-report: error: health database {args.db} does not exist', file=sys.stderr)
            return 2
        text, stats = build_report(args.db, args.bag, args.title, args.crossing_id)
    except (ValueError, OSError, sqlite3.Error) as exc:
        print(f'crossing-report: error: {exc}', file=sys.stderr)
        return 2
    if stats.crossings == 0:
        print(f'crossing-report: error: no assessments in {args.db}', file=sys.stderr)
        return 2
    Path(args.out).write_text(text, encoding='utf-8')
    levels = ', '.join(f'{n} {k}' for k, n in sorted(stats.levels.items()))
    print(f'{stats.crossings} crossings ({levels}), {stats.windows} window figures -> {args.out}')
    if stats.missing_windows:
        print(f'no window in the bags for: {", ".join(stats.missing_windows)}', file=sys.stderr)
    return 0


if __name__ == '__main__':
    sys.exit(main())
