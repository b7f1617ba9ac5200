"""`crossing-score --truth TRUTH.json --assessments A.json [--crossings C.json] [--json OUT]`:
score one run's assessments (crossing-batch --json) and crossing verdicts (--crossings-json)
against the truth the simulation wrote (`crossing-sim route --truth`).

Expected verdicts (thesis 5.3.3, 5.4): nominal -> nominal, type1 -> type 1, type2 -> type 2,
repaired -> type 1 (the repair left the uneven deformation). A degraded crossing is "typed
right" when its verdict contains the expected type (the repaired state of the reduced FE model
also keeps a weaker nose irregularity, so type1+type2 counts as right for it; the confusion
matrices show every combination). A false alarm is any type on a nominal crossing.

Wheel passages are matched to the truth's impacts by crossing, wheel and time (within
`MATCH_TOLERANCE_S`). Input that does not fit is an error, never a silent score: an empty
assessment list, more than one run, crossing ids the truth does not know, or passages with no
truth impact near them (a truth file of another run).
"""
from __future__ import annotations

import argparse
import json
import sys
from collections import Counter
from pathlib import Path

import numpy as np

EXPECTED = {'nominal': 'nominal', 'type1': 'type1', 'type2': 'type2', 'repaired': 'type1'}
LABELS = ('nominal', 'type1', 'type2', 'type1+type2', 'not_assessed')
MATCH_TOLERANCE_S = 1.0


def _label(t1, t2, assessed: bool = True) -> str:
    if not assessed:
        return 'not_assessed'
    return {(False, False): 'nominal', (True, False): 'type1', (False, True): 'type2',
            (True, True): 'type1+type2'}[(bool(t1), bool(t2))]


def _typed_right(state: str, label: str) -> bool:
    want = EXPECTED[state]
    return label == 'nominal' if want == 'nominal' else want in label.split('+')


def _load(path: str, what: str):
    try:
        return json.loads(Path(path).read_text())
    except OSError as e:
        raise ValueError(f'{what} {path}: cannot read ({e.strerror})') from None
    except json.JSONDecodeError as e:
        raise ValueError(f'{what} {path}: not JSON ({e.msg} at line {e.lineno})') from None


def _confusion(pairs) -> dict:
    c = Counter(pairs)
    states = sorted({s for s, _ in c})
    return {s: {lab: c[(s, lab)] for lab in LABELS} for s in states}


def score(truth: dict, assessments: list, crossings: list | None = None) -> dict:
    """The scores as a JSON-able dict; ValueError on input that does not fit (module doc)."""
    if not isinstance(truth, dict) or 'crossings' not in truth or 'impacts' not in truth:
        raise ValueError('truth: not a crossing-sim truth file (needs "crossings" and "impacts")')
    if not isinstance(assessments, list) or not assessments:
        raise ValueError('assessments: empty run (no wheel passage to score)')
    runs = sorted({a.get('run_id', '') for a in assessments})
    if len(runs) > 1:
        raise ValueError(f'assessments hold {len(runs)} runs {runs}; score one run against its own truth')
    state = {c['id']: c['state'] or 'fe' for c in truth['crossings']}
    unknown = sorted({a['crossing_id'] for a in assessments} - set(state))
    if unknown:
        raise ValueError(f'assessments name crossings the truth does not know: {unknown[:5]}'
                         f'{" ..." if len(unknown) > 5 else ""}')
    impacts: dict[tuple, list] = {}
    for i in truth['impacts']:
        impacts.setdefault((i['crossing_id'], i['wheel']), []).append(i)
    matched, unmatched, used = [], [], set()
    for a in assessments:
        cands = [i for i in impacts.get((a['crossing_id'], a['wheel']), []) if id(i) not in used]
        best = min(cands, key=lambda i: abs(i['time_ns'] - a['stamp_ns']), default=None)
        if best is None or abs(best['time_ns'] - a['stamp_ns']) > MATCH_TOLERANCE_S * 1e9:
            unmatched.append(a)
            continue
        used.add(id(best))
        matched.append((a, best))
    if unmatched:
        a = unmatched[0]
        raise ValueError(f'truth does not match the assessments: {len(unmatched)} of {len(assessments)} passages '
                         f'have no truth impact within {MATCH_TOLERANCE_S:g} s (first: {a["crossing_id"]} '
                         f'{a["wheel"]} at {a["stamp_ns"]} ns); another run\'s truth?')
    n_expected = len(truth['impacts'])
    wheel_pairs = [(state[a['crossing_id']], _label(a['type1_detected'], a['type2_detected'], a['assessed']))
                   for a, _ in matched]
    per_wheel = {}
    for wheel in sorted({a['wheel'] for a, _ in matched}):
        nom = [a for a, i in matched if a['wheel'] == wheel and state[a['crossing_id']] == 'nominal' and a['assessed']]
        fa = sum(bool(a['type1_detected'] or a['type2_detected']) for a in nom)
        deg = [(state[a['crossing_id']], _label(a['type1_detected'], a['type2_detected'])) for a, i in matched
               if a['wheel'] == wheel and state[a['crossing_id']] in ('type1', 'type2', 'repaired') and a['assessed']]
        per_wheel[wheel] = {'nominal_passages': len(nom), 'false_alarms': fa,
                            'false_alarm_pct': 100.0 * fa / len(nom) if nom else None,
                            'degraded_passages': len(deg),
                            'degraded_typed_right': sum(_typed_right(s, lab) for s, lab in deg)}
    err = np.array([a['impact_distance_m'] - i['distance_from_nose_m'] for a, i in matched
                    if a.get('impact_distance_m') is not None])
    out = {
        'run_id': runs[0], 'scenario': truth.get('scenario', ''),
        'passages_found': len(matched), 'passages_expected': n_expected,
        'passages_not_assessed': sum(not a['assessed'] for a, _ in matched),
        'passage_confusion': _confusion(wheel_pairs), 'per_wheel': per_wheel,
        'impact_error_m': ({'mean': float(err.mean()), 'max_abs': float(np.abs(err).max()), 'n': int(err.size)}
                           if err.size else None),
    }
    if crossings is not None:
        out.update(score_crossings(state, crossings, runs[0]))
    return out


def score_crossings(state: dict, crossings: list, run_id: str) -> dict:
    if not isinstance(crossings, list) or not crossings:
        raise ValueError('crossings: empty (no crossing verdict to score)')
    unknown = sorted({c['crossing_id'] for c in crossings} - set(state))
    if unknown:
        raise ValueError(f'crossing verdicts name crossings the truth does not know: {unknown[:5]}')
    other = sorted({c['run_id'] for c in crossings} - {run_id})
    if other:
        raise ValueError(f'crossing verdicts of runs {other} beside the assessments\' run {run_id!r}')
    pairs = [(state[c['crossing_id']], c['verdict']) for c in crossings]
    passed = {c['crossing_id'] for c in crossings}
    nominal = [lab for s, lab in pairs if s == 'nominal' and lab != 'not_assessed']
    degraded = [(s, lab) for s, lab in pairs if s in ('type1', 'type2', 'repaired')]
    fa = sum(lab != 'nominal' for lab in nominal)
    right = sum(_typed_right(s, lab) for s, lab in degraded)
    exact = sum(lab == EXPECTED[s] for s, lab in degraded)
    missed = sum(lab == 'nominal' for _, lab in degraded)
    conf_right = [c['confidence'] for c in crossings if c['verdict'] != 'not_assessed'
                  and _typed_right(state[c['crossing_id']], c['verdict'])]
    conf_wrong = [c['confidence'] for c in crossings if c['verdict'] != 'not_assessed'
                  and not _typed_right(state[c['crossing_id']], c['verdict'])]
    return {
        'crossings_passed': len(passed), 'crossings_in_truth': len(state),
        'crossing_confusion': _confusion(pairs),
        'nominal_crossings': len(nominal), 'false_alarms': fa,
        'false_alarms_per_100_nominal': 100.0 * fa / len(nominal) if nominal else None,
        'degraded_crossings': len(degraded), 'degraded_typed_right': right,
        'degraded_typed_right_pct': 100.0 * right / len(degraded) if degraded else None,
        'degraded_exact': exact, 'detections_missed': missed,
        'crossings_not_assessed': sum(lab == 'not_assessed' for _, lab in pairs),
        'mean_confidence_right': float(np.mean(conf_right)) if conf_right else None,
        'mean_confidence_wrong': float(np.mean(conf_wrong)) if conf_wrong else None,
    }


def format_score(s: dict) -> str:
    lines = [f'run {s["run_id"]} ({s["scenario"]}): '
             f'wheel passages found {s["passages_found"]}/{s["passages_expected"]}, '
             f'{s["passages_not_assessed"]} not assessed']
    for wheel, w in s['per_wheel'].items():
        pct = '-' if w['false_alarm_pct'] is None else f'{w["false_alarm_pct"]:.1f} %'
        lines.append(f'  {wheel:8} wheel: false alarms {w["false_alarms"]}/{w["nominal_passages"]} nominal ({pct}), '
                     f'degraded typed right {w["degraded_typed_right"]}/{w["degraded_passages"]}')
    if s['impact_error_m']:
        e = s['impact_error_m']
        lines.append(f'  impact along-track error: mean {e["mean"]:+.3f} m, max |{e["max_abs"]:.3f}| m over {e["n"]}')
    for title, key in (('per passage', 'passage_confusion'), ('per crossing', 'crossing_confusion')):
        if key not in s:
            continue
        lines.append(f'  confusion {title} (truth state x verdict): ' + ' '.join(f'{lab:>12}' for lab in LABELS))
        for st, row in s[key].items():
            lines.append(f'    {st:10} ' + ' '.join(f'{row[lab]:>12d}' for lab in LABELS))
    if 'false_alarms' in s:
        fa = s['false_alarms_per_100_nominal']
        lines.append(f'  crossings: {s["crossings_passed"]}/{s["crossings_in_truth"]} passed, false alarms '
                     f'{s["false_alarms"]}/{s["nominal_crossings"]} nominal '
                     f'({"-" if fa is None else f"{fa:.1f}"} per 100), '
                     f'degraded typed right {s["degraded_typed_right"]}/{s["degraded_crossings"]} '
                     f'(exact {s["degraded_exact"]}), missed {s["detections_missed"]}')
    return '\n'.join(lines)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog='crossing-score', description=__doc__.split('\n\n')[0])
    ap.add_argument('--truth', required=True, help='truth JSON of the run (crossing-sim route --truth)')
    ap.add_argument('--assessments', required=True, help='assessments JSON (crossing-batch --json)')
    ap.add_argument('--crossings', help='crossing verdicts JSON (crossing-batch --crossings-json)')
    ap.add_argument('--json', help='write the scores here')
    args = ap.parse_args(argv)
    try:
        s = score(_load(args.truth, 'truth'), _load(args.assessments, 'assessments'),
                  _load(args.crossings, 'crossings') if args.crossings else None)
    except (ValueError, KeyError, TypeError) as exc:
        msg = f'missing field {exc}' if isinstance(exc, KeyError) else str(exc)
        print(f'crossing-score: error: {msg}', file=sys.stderr)
        return 2
    print(format_score(s))
    if args.json:
        Path(args.json).write_text(json.dumps(s, indent=1))
    return 0


if __name__ == '__main__':
    sys.exit(main())
