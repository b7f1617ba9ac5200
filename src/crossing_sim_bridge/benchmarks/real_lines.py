#!/usr/bin/env python3
"""Localization on real lines (issue 16): the shipped benchmark route set of the simulation bridge
(curves of R 190-2000 m with an S-curve, stops of 30 s and 120 s, a reversal, a 120 s tunnel,
three GPS jumps of 20-50 m) run through the localizer core, plus a heading error of 25 deg put
into the filter shortly after the start and in mid-run. Prints per route and in total: passages
expected / found / invented / flagged ``position_uncertain`` / lost (not found and not flagged),
the impact origin error (max, by speed), the passages whose flag disagrees with the fused
position's error at their impact (flagged although within 3 sigma + 0.1 m; beyond it and not
flagged: silently misplaced; a passage placed by the re-trace after a large correction is judged
by its own window's along-track error and sigma, not the forward filter's), and the recovery
time after each transient (from the end of the transient, i.e. the first good GPS, until the
fused position is consistent again: along-track error within 3 sigma + 0.1 m, lateral within
3 m, `PositionFilter.trusted`, for 5 s).

    python benchmarks/real_lines.py [--routes A.yaml B.yaml ...] [--no-heading-errors] [--heading-error-deg 35]

Probe routes unlike the shipped set (and any that showed a failure) are in benchmarks/routes/.
"""
from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np

from crossing_detector.fusion import PSI
from crossing_detector.localizer import Localizer, LocalizerConfig
from crossing_detector.localizer_records import fix_record, tacho_record, velocity_record
from crossing_detector.register import Register

CONFIG = Path(__file__).resolve().parents[2] / 'crossing_sim_bridge' / 'config'
PROBES = Path(__file__).resolve().parent / 'routes'
#: the shipped set, then every probe route of routes/ (routes unlike the shipped set, each added where
#: it once showed a failure: R 150 m hairpins, stand-stills before, on and between noses, reversals right
#: after a crossing, running rear first, starts in a tunnel or inside a window, tunnels over whole tight
#: curves, GPS offsets of 50-80 s, jumps during stops; each file says what it is). A probe that fails
#: is listed in docs/localizer.md and still runs here.
ROUTES = (CONFIG / 'bench_curves_r190.yaml', CONFIG / 'bench_tunnel_r600.yaml', CONFIG / 'bench_reversal_r2000.yaml',
          *sorted(PROBES.glob('*.yaml')))
HEADING_ERROR_DEG = 25.0
TARGET_S = 10.0


def coach_record(ev):
    """One `crossing_sim_bridge.coach_run` event as a localizer input record (by the same rules as
    the node's messages: `localizer_records.fix_record`, `velocity_record`)."""
    from crossing_sim_bridge.coach_run import SimFix, SimVelocity, SimTacho
    m = ev.payload
    if isinstance(m, SimTacho):
        r = m.reading
        return tacho_record(r.stamp_ns, r.distance_m, r.direction, r.speed_mps)
    if isinstance(m, SimFix):
        return fix_record(m.stamp_ns, m.latitude_deg, m.longitude_deg, m.covariance_m2, m.covariance_type, m.status)
    if isinstance(m, SimVelocity):
        return velocity_record(m.stamp_ns, m.east_mps, m.north_mps)
    return m


def feed_coach_event(loc: Localizer, ev) -> list:
    """One `crossing_sim_bridge.coach_run` event into a `Localizer` core (as the node would)."""
    record = coach_record(ev)
    return [] if record is None else loc.feed(record)


def _transients(sc, heading_errors_s: tuple[float, ...],
                heading_error_deg: float = HEADING_ERROR_DEG) -> list[tuple[str, float, float]]:
    """(name, start_s, end_s) of every transient of the run: outages, jumps, stops, the reversal,
    injected heading errors (instantaneous)."""
    out = [(f'outage {d:.0f} s', s, s + d) for s, d in sc.gps.outages]
    out += [(f'jump {math.hypot(e, n):.0f} m / {d:.0f} s', s, s + d) for s, d, e, n in sc.gps.jumps]
    r_t = float(sc.kinematics.time_at(sc.reverse_p_m)) if sc.reverse_at_m is not None else None
    for a, b in sc.kinematics.stop_windows_s:
        name = 'reversal' if r_t is not None and a - 1e-3 <= r_t <= b + 1e-3 else f'stop {b - a:.0f} s'
        out.append((name, a, b))
    out += [(f'heading error {heading_error_deg:.0f} deg', t, t) for t in heading_errors_s]
    return sorted(out, key=lambda x: x[1])


def run_route(path: Path, heading_errors: bool = True, heading_error_deg: float = HEADING_ERROR_DEG) -> dict:
    from crossing_sim_bridge.coach_run import CoachRun
    from crossing_sim_bridge.scenario import load_scenario
    sc = load_scenario(path)
    coach = CoachRun(sc)
    loc = Localizer(Register(tuple(coach.register())), LocalizerConfig(run_id=sc.name))
    f = loc.filter
    retraced = set()           # (crossing id, direction) placed by the re-trace: judged by their own position
    after = loc.retracer.after

    def record_retraced(*args, **kwargs):
        out = after(*args, **kwargs)
        retraced.update((loc.geometry.crossings[r.trig.index].id, r.trig.direction) for r in out)
        return out
    loc.retracer.after = record_retraced
    outages = [(s, s + d) for s, d in sc.gps.outages]
    # heading errors: 8 s after the start, and in mid-run at a moment with GPS and motion
    inject = []
    if heading_errors:
        mid = 0.5 * sc.duration_s
        while any(a - 5 <= mid <= b + 15 for _, a, b in _transients(sc, ())) and mid < sc.duration_s - 30:
            mid += 5.0
        inject = [8.0, mid]
    todo = list(inject)
    passages, samples = [], []         # samples: (t, along error, lateral error, sigma, trusted)
    stops = sc.kinematics.stop_windows_s
    last_t, t0 = -math.inf, time.perf_counter()
    for ev in coach.events():
        passages += feed_coach_event(loc, ev)
        if not f.initialized or f.state_ns is None:
            continue
        t = (f.state_ns - sc.start_time_ns) * 1e-9
        t_ev = (ev.time_ns - sc.start_time_ns) * 1e-9
        if t_ev > t and any(a <= t_ev <= b for a, b in stops):
            t = t_ev      # standing: no tacho edge moves the state, but it is still scored (drift, trust)
        if todo and t >= todo[0]:
            todo.pop(0)
            f.x[PSI] += math.radians(heading_error_deg)
        if t - last_t >= 0.1:
            last_t = t
            p = float(sc.kinematics.state(t)[0])
            lat, lon, h = sc.route.position(sc.route_s(p))
            e, n = loc.plane.to_en(float(lat[0]), float(lon[0]))
            hd = math.radians(float(h[0])) + (0.0 if sc.route_sign_at(p) > 0 else math.pi)
            u = np.array([math.sin(hd), math.cos(hd)])
            err = f.position_en - np.array([e, n])
            samples.append((t, float(err @ u), float(err @ [-u[1], u[0]]), f.sigma_along_m(hd), f.trusted))
    passages += loc.flush()
    elapsed = time.perf_counter() - t0
    s = np.array(samples, dtype=float)
    placed = (np.abs(s[:, 1]) <= 3 * s[:, 3] + 0.1) & (np.abs(s[:, 2]) <= 3.0)   # error within its sigma
    ok = placed & (s[:, 4] > 0)
    transients = _transients(sc, tuple(inject), heading_error_deg)
    recoveries = []
    for i, (name, _a, b) in enumerate(transients):
        nxt = transients[i + 1][1] if i + 1 < len(transients) else s[-1, 0]
        in_outage = [(oa, ob) for oa, ob in outages if oa <= b < ob]
        start = in_outage[0][1] if in_outage else b        # good GPS again
        m = s[:, 0] >= start
        rec = math.nan
        good = np.flatnonzero(m & ok)
        for j in good:               # first time from which it stays consistent for 5 s (or until next)
            window = (s[:, 0] >= s[j, 0]) & (s[:, 0] <= min(s[j, 0] + 5.0, nxt))
            if np.all(ok[window]):
                rec = max(0.0, s[j, 0] - start)
                break
        recoveries.append((name, start, rec))
    # score passages against the impact truth
    vertical = {c.name for c in coach.channels if c.axis == 'vertical'}
    truth = {(i.crossing_id, i.direction, ch): i for i in coach.impacts for ch in i.channels if ch in vertical}
    found, flagged, invented, errors, details = set(), set(), 0, [], []
    over, under = [], []         # at the impact: flagged, error within 3 sigma / error beyond it, not flagged
    for p in passages:
        key = (p.crossing_id, p.direction, p.channel_name)
        t = truth.get(key)
        if t is None:
            invented += 1
            continue
        t_s = (t.time_ns - sc.start_time_ns) * 1e-9
        # the impact's source sample from its stamp (a window with a `standstill_cut` is not contiguous)
        impact_sample = round((p.stamp_ns - sc.start_time_ns) * coach.fs / 1e9)
        offset_m = (impact_sample - t.sample_index) / coach.fs * t.speed_mps
        if key[:2] in retraced and 'impact_not_found' not in p.flags:
            # the smoother's position, not the forward filter's at the impact: the window's own along
            # error (fused distance of the found impact minus its true distance = -(shift + offset))
            consistent = abs(p.alignment_shift_m + offset_m) <= 3 * p.position_sigma_m + 0.1
        else:
            consistent = bool(placed[min(int(np.searchsorted(s[:, 0], t_s)), len(ok) - 1)])
        if consistent == ('position_uncertain' in p.flags):
            (over if consistent else under).append((key, round(t_s, 1)))
        details.append((key, round(t.speed_mps, 1), round(offset_m, 4),
                        round(p.position_sigma_m, 2), round(p.alignment_shift_m, 2), p.flags))
        if 'position_uncertain' in p.flags:
            flagged.add(key)
        if 'impact_not_found' in p.flags or 'truncated' in p.flags:
            continue
        if abs(offset_m) > 0.5:
            continue                 # a window cut at the wrong place is not a found passage
        found.add(key)
        errors.append((t.speed_mps, offset_m, p.direction == 'facing'))
    lost = set(truth) - found - flagged
    return dict(name=sc.name, expected=len(truth), found=len(found), invented=invented, flagged=len(flagged),
                lost=sorted(lost), errors=np.array(errors, dtype=float).reshape(-1, 3), recoveries=recoveries,
                duration_s=sc.duration_s, elapsed_s=elapsed, details=details, status=loc.status(),
                over_flagged=over, under_flagged=under, samples=s,
                flagged_found=len(flagged & found))


def report(results: list[dict]) -> bool:
    print(f"{'route':24s} {'expected':>8s} {'found':>6s} {'invented':>8s} {'flagged':>7s} {'lost':>5s} "
          f"{'max|origin err| m':>17s}")
    for r in results:
        e = r['errors']
        print(f"{r['name']:24s} {r['expected']:8d} {r['found']:6d} {r['invented']:8d} {r['flagged']:7d} "
              f"{len(r['lost']):5d} {np.abs(e[:, 1]).max() if e.size else math.nan:17.4f}"
              f"   ({r['duration_s']:.0f} s simulated, localized in {r['elapsed_s']:.1f} s)")
        if r['lost']:
            print('    lost:', ', '.join(f'{c} {d} {ch}' for c, d, ch in r['lost']))
        for name, rows in (('flagged, position error within 3 sigma at the impact', r['over_flagged']),
                           ('NOT flagged, position error beyond 3 sigma at the impact', r['under_flagged'])):
            if rows:
                print(f'    {name}:', ', '.join(f'{c} {d} {ch} at {t:.1f} s' for (c, d, ch), t in rows))
    e = np.concatenate([r['errors'] for r in results])
    tot = {k: sum(r[k] for r in results) for k in ('expected', 'found', 'invented', 'flagged', 'flagged_found')}
    lost = sum(len(r['lost']) for r in results)
    print(f"{'all':24s} {tot['expected']:8d} {tot['found']:6d} {tot['invented']:8d} {tot['flagged']:7d} {lost:5d} "
          f"{np.abs(e[:, 1]).max():17.4f}   (flagged and still found: {tot['flagged_found']})")
    print('\nimpact origin error by speed (found windows; the origin is the localizer\'s `assess.locate_impact`: '
          'the landing among the SAWP[230,350] crests, scored by SAWP / speed^2 and nearest the nose tip within '
          '0.3 m (impact_search), then the first major ABA peak of its response, thesis 4.3.1, 5.2.1, 5.2.2; '
          'against the FE model\'s landing):')
    print(f"{'speed m/s':>12s} {'direction':>9s} {'windows':>8s} {'mean m':>8s} {'max|e| m':>9s}")
    for v in sorted({round(x) for x in e[:, 0]}):
        for name, facing in (('facing', 1.0), ('trailing', 0.0)):
            sel = e[(np.round(e[:, 0]) == v) & (e[:, 2] == facing)]
            if sel.size:
                print(f"{v:12.0f} {name:>9s} {len(sel):8d} {sel[:, 1].mean():+8.4f} {np.abs(sel[:, 1]).max():9.4f}")
    print(f'\nrecovery after each transient (target <= {TARGET_S:.0f} s of good GPS):')
    print(f"{'route':24s} {'transient':24s} {'good GPS at s':>13s} {'recovery s':>10s}")
    worst = 0.0
    for r in results:
        for name, start, rec in r['recoveries']:
            worst = max(worst, rec if math.isfinite(rec) else math.inf)
            print(f"{r['name']:24s} {name:24s} {start:13.1f} {rec:10.1f}")
    ok = (lost == 0 and tot['invented'] == 0 and bool(np.abs(e[:, 1]).max() <= 0.05) and worst <= TARGET_S)
    print('\ntarget (none lost outside flagged windows, none invented, |origin error| <= 0.05 m, '
          f'recovery <= {TARGET_S:.0f} s):', 'MET' if ok else 'NOT MET')
    return ok


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--routes', nargs='+', default=[str(r) for r in ROUTES])
    ap.add_argument('--no-heading-errors', action='store_true', help='do not put heading errors into the filter')
    ap.add_argument('--heading-error-deg', type=float, default=HEADING_ERROR_DEG,
                    help='size of the injected heading errors [deg]')
    args = ap.parse_args()
    results = [run_route(Path(p), not args.no_heading_errors, args.heading_error_deg) for p in args.routes]
    report(results)


if __name__ == '__main__':
    main()
