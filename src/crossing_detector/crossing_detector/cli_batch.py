"""`crossing-batch BAG --register REG --params PROFILE.yaml`: a whole bag through the batch path.

The raw topics of the bag (aba/raw, tacho, gps/fix, gps/vel) go through the same localizer core
as `localizer_node` and every passage through the same `evaluate` as `detector_node`, with the
settings of the same ROS 2 parameter file the nodes run with (sections `localizer_node` and
`detector_node`), so an office replay gives the numbers of the onboard run. Writes the health
database (`--db`), a JSON list of the assessments (`--json`), a bag of the passages and
assessments (`--out-bag`, which `crossing-report` and `crossing-calibrate` read) and prints the
health table. `--recorded-passages` skips the localizer and assesses the bag's own
`crossings/passage` messages.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import warnings
from pathlib import Path
from typing import Iterator

from aba_acquisition import topics
from aba_acquisition.bag import BagDamageWarning, FileDamage
from aba_acquisition.params import load_node_params

from . import SOFTWARE_VERSION
from .assess import DetectorConfig
from .calibration import Calibration
from .crossing_verdict import CrossingCollector
from .evaluation import LEVEL_NAMES, detector_settings, evaluate
from .health_db import HealthDB, health_record
from .health_table import format_crossing_table, format_table
from .localizer import LocalizerConfig
from .localizer_input import NODE_ONLY_PARAMS
from .passage import Passage

LOCALIZER_NODE, DETECTOR_NODE = 'localizer_node', 'detector_node'


def localizer_config(params: dict) -> LocalizerConfig:
    return LocalizerConfig.from_mapping({k: v for k, v in params.items() if k not in NODE_ONLY_PARAMS})


def passages(args, register_path: str, loc_config: LocalizerConfig, damage: list) -> Iterator[Passage]:
    if args.recorded_passages:
        from .recorded_passages import read_passages
        yield from read_passages(args.bags, damage)
        return
    from .batch import iter_bag_passages
    from .register import load_register
    register = load_register(register_path)
    for w in register.warnings:
        print(f'crossing-batch: warning: {w}', file=sys.stderr)
    for bag in args.bags:
        yield from iter_bag_passages(bag, register, loc_config, damage=damage)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog='crossing-batch', description=__doc__.split('\n\n')[0])
    p.add_argument('bags', nargs='+', help='bags (rosbag2 directories or .mcap files) of one or more runs')
    p.add_argument('--params', help='ROS 2 parameter file of the live run (localizer_node, detector_node)')
    p.add_argument('--register', help='crossing register (.csv/.geojson); default: localizer_node.register_path')
    p.add_argument('--calibration', help='calibration file; default: detector_node.calibration_file')
    p.add_argument('--run-id', default=None, help='run id stored with the assessments')
    p.add_argument('--db', help='append the assessments to this health store (SQLite path or postgresql://...)')
    p.add_argument('--json', help='write the assessments as a JSON list here')
    p.add_argument('--crossings-json', help='write the crossing verdicts (one per run and crossing passed, every '
                   'wheel combined, with confidence) as a JSON list here')
    p.add_argument('--out-bag', help='write crossings/passage and crossings/assessment to this new bag')
    p.add_argument('--recorded-passages', action='store_true',
                   help='assess the bag\'s crossings/passage messages instead of localizing its raw topics')
    p.add_argument('--quiet', action='store_true', help='no health table')
    return p


@dataclasses.dataclass(frozen=True)
class BatchSettings:
    """Everything a batch run is processed with, from the parameter file and the command line."""
    register_path: str
    loc_config: LocalizerConfig
    det_config: DetectorConfig
    error_severity: float
    calibration_path: str
    calibration: Calibration | None
    wheels: int = 0                   # detector_node.instrumented_wheels: wheel passages per crossing pass


def load_settings(params_path: str | None, register: str | None, calibration: str | None,
                  run_id: str | None = None, need_register: bool = True) -> BatchSettings:
    """The settings of `crossing-batch`/`crossing-fleet`: the `localizer_node` and `detector_node`
    sections of a ROS 2 parameter file, overridden by an explicit register and calibration file."""
    loc_params = load_node_params(params_path, LOCALIZER_NODE) if params_path else {}
    det_params = load_node_params(params_path, DETECTOR_NODE) if params_path else {}
    loc_config = localizer_config(loc_params)
    if run_id is not None:
        loc_config = dataclasses.replace(loc_config, run_id=run_id)
    det_config, error_severity = detector_settings(det_params)
    register_path = register or loc_params.get('register_path', '')
    if need_register and not register_path:
        raise ValueError('no register: give --register or localizer_node.register_path in --params')
    cal_path = calibration if calibration is not None else det_params.get('calibration_file', '')
    cal = Calibration.load(cal_path) if cal_path else None
    if cal is not None:
        cal.check_config(det_config)
    return BatchSettings(register_path, loc_config, det_config, error_severity, cal_path, cal,
                         int(det_params.get('instrumented_wheels', 0)))


def main(argv: list[str] | None = None) -> int:
    """Exit codes: 0 done; 1 done, but an input bag was damaged (its intact part was processed,
    what was skipped is said on stderr), or no passage at all in the input; 2 error (one line)."""
    args = build_parser().parse_args(argv)
    warnings.simplefilter('ignore', BagDamageWarning)    # reported once, with counts, at the end
    try:
        st = load_settings(args.params, args.register, args.calibration, args.run_id,
                           need_register=not args.recorded_passages)
        return run(args, st.register_path, st.loc_config, st.det_config, st.error_severity, st.calibration,
                   st.wheels)
    except (OSError, ValueError) as exc:
        print(f'crossing-batch: error: {exc}', file=sys.stderr)
        return 2


def run(args, register_path: str, loc_config: LocalizerConfig, det_config: DetectorConfig,
        error_severity: float, calibration: Calibration | None, wheels: int = 0) -> int:
    db = HealthDB(args.db) if args.db else None
    writer = None
    if args.out_bag:
        from aba_acquisition.bag import BagWriter, run_metadata
        writer = BagWriter(args.out_bag, metadata=run_metadata(run_id=loc_config.run_id, parameters={
            'tool': 'crossing-batch', 'inputs': [str(b) for b in args.bags]}))
    records, out_json, verdicts = [], [], []
    damage: list[FileDamage] = []
    collector = CrossingCollector(calibration, det_config, error_severity, wheels)
    try:
        for passage in passages(args, register_path, loc_config, damage):
            if args.run_id is not None:
                passage = dataclasses.replace(passage, run_id=args.run_id)
            ev = evaluate(passage, calibration, det_config, error_severity)
            rec = health_record(passage, ev, det_config, SOFTWARE_VERSION)
            records.append(rec)
            if db is not None:
                db.append(rec)
            if writer is not None:
                _write(writer, passage, ev, det_config, SOFTWARE_VERSION)
            out_json.append({**dataclasses.asdict(rec), 'level_name': LEVEL_NAMES[ev.level]})
            verdicts += collector.add(passage, ev)
        verdicts += collector.flush()
        if db is not None:
            from .crossing_db import CrossingStore
            CrossingStore(db, det_config).append_verdicts(verdicts)
    finally:
        if db is not None:
            db.close()
        if writer is not None:
            writer.close()
    for d in damage:
        print(f'crossing-batch: warning: damaged input, processed its intact part: {d.describe()}', file=sys.stderr)
    if not records:
        print('crossing-batch: error: no crossing passage in the input (empty run?)', file=sys.stderr)
        return 1
    if args.json:
        Path(args.json).write_text(json.dumps(out_json, indent=1))
    if args.crossings_json:
        Path(args.crossings_json).write_text(json.dumps([v.to_json() for v in verdicts], indent=1))
    if not args.quiet:
        print(format_table(records))
        print()
        print(format_crossing_table(verdicts))
    print(f'crossing-batch: {len(records)} passages, '
          f'{sum(r.assessed for r in records)} assessed; {len(verdicts)} crossing verdicts '
          f'({sum(v.verdict not in ("nominal", "not_assessed") for v in verdicts)} degraded, '
          f'{sum(v.verdict == "not_assessed" for v in verdicts)} not assessed)', file=sys.stderr)
    return 1 if damage else 0


def _write(writer, passage: Passage, ev, det_config: DetectorConfig, version: str) -> None:
    from .assessment_conv import assessment_to_msg
    from .passage_conv import passage_to_msg
    pmsg = passage_to_msg(passage)
    amsg = assessment_to_msg(passage, ev.assessment, ev.calibration_state, ev.level, ev.message, det_config, version)
    writer.write(topics.PASSAGE.name, topics.PASSAGE.msgtype, pmsg, passage.stamp_ns)
    writer.write(topics.ASSESSMENT.name, topics.ASSESSMENT.msgtype, amsg, passage.stamp_ns)


if __name__ == '__main__':
    sys.exit(main())
