#!/usr/bin/env python3
"""Localizer accuracy on a simulated out-and-back route (issue 6): GPS noise 3 m (1 sigma), one
60 s outage, multipath jumps, 0.5 % wheel diameter error, >= 10 crossings passed in both
directions. Prints found / missed / invented passages, direction and wheel correctness, and the
impact origin error (the window origin's true distance from the simulated impact).

    python benchmarks/localizer_accuracy.py [--crossings 12] [--speed 15] [--seeds 1 2 3]
    python benchmarks/localizer_accuracy.py --bridge config/scenario_demo.yaml

The default generator is `crossing_detector.localizer_sim` (damped 280/550 Hz bursts); with
``--bridge`` the run comes from the simulation bridge (`crossing_sim_bridge.coach_run`: FE-based
crossing responses, welds, plain-track vibration, Gauss-Markov GPS error) and is scored against its
impact truth (sample index of each wheel's impact).
"""
from __future__ import annotations

import argparse
import time

import numpy as np

from crossing_detector.localizer import Localizer, LocalizerConfig
from crossing_detector.localizer_sim import T0_NS, SimulatedRun, feed, two_way_route
from crossing_detector.register import Register


def run(seed: int, n_crossings: int, speed_mps: float, outage_start_s: float,
        gps_correlation_s: float = 0.0) -> dict:
    cfg = two_way_route(n_crossings, seed=seed, speed_mps=speed_mps, gps_sigma_m=3.0,
                        gps_correlation_s=gps_correlation_s,
                        diameter_error=0.005, outage=(outage_start_s, 60.0),
                        jumps=((40.0, 40.0, 1), (outage_start_s + 150.0, 25.0, 3), (350.0, 60.0, 2)))
    sc = SimulatedRun(cfg)
    loc = Localizer(Register(sc.crossings), LocalizerConfig())
    t0 = time.perf_counter()
    passages = feed(loc, sc.events())
    elapsed = time.perf_counter() - t0
    truth = {(t.crossing_id, t.direction, t.channel_name): t for t in sc.truth}
    s_of = {c.id: sc_c.s_m for c, sc_c in zip(sc.crossings, cfg.crossings)}
    found, invented, wrong_dir, wrong_wheel, errors, incomplete, flags = set(), 0, 0, 0, [], 0, {}
    fused, sigmas = [], []
    def running_sign(stamp_ns: int) -> int:            # +1 up the route (first leg), -1 back
        return sc.motion_sign((stamp_ns - T0_NS) * 1e-9)

    truth_pass = {(t.crossing_id, t.channel_name, running_sign(t.stamp_ns)): t for t in sc.truth}
    for p in passages:
        t = truth_pass.get((p.crossing_id, p.channel_name, running_sign(p.stamp_ns)))
        if t is None:
            invented += 1
            continue
        found.add((t.crossing_id, t.direction, t.channel_name))
        wrong_dir += p.direction != t.direction
        wrong_wheel += p.wheel != t.wheel
        true_impact_past_nose = running_sign(t.stamp_ns) * (t.impact_s_m - s_of[t.crossing_id])
        origin_past_nose = sc.wheel_distance_past_nose(p.crossing_id, p.channel_name, p.stamp_ns)
        errors.append(origin_past_nose - true_impact_past_nose)
        # where the fused position alone put the origin (before the signal-based refinement)
        fused.append(p.impact_distance_m - p.alignment_shift_m - origin_past_nose)
        sigmas.append(p.position_sigma_m)
        incomplete += not p.complete
        for fl in p.flags:
            flags[fl] = flags.get(fl, 0) + 1
    missed = set(truth) - found
    e = np.array(errors)
    return dict(seed=seed, truth=len(truth), passages=len(passages), found=len(found), missed=len(missed),
                invented=invented, wrong_direction=wrong_dir, wrong_wheel=wrong_wheel,
                incomplete=incomplete, flags=flags, errors=e, status=loc.status(), elapsed_s=elapsed,
                fused=np.array(fused), sigmas=np.array(sigmas),
                duration_s=sc.duration_s,
                crossing_passes=len({(t.crossing_id, t.direction) for t in sc.truth}))


def run_bridge(scenario_path: str) -> dict:
    """The bridge's run through the localizer core, scored against the bridge's impact truth."""
    from crossing_sim_bridge.coach_run import CoachRun
    from crossing_sim_bridge.scenario import load_scenario
    from real_lines import feed_coach_event       # this directory (run as a script)
    run_ = CoachRun(load_scenario(scenario_path))
    loc = Localizer(Register(tuple(run_.register())), LocalizerConfig())
    passages = []
    t0 = time.perf_counter()
    for ev in run_.events():
        passages += feed_coach_event(loc, ev)
    passages += loc.flush()
    elapsed = time.perf_counter() - t0
    truth = {(i.crossing_id, i.direction, ch): i for i in run_.impacts for ch in i.channels}
    found, invented, wrong_dir, wrong_wheel, errors, fused, sigmas, flags = set(), 0, 0, 0, [], [], [], {}
    for p in passages:
        t = truth.get((p.crossing_id, p.direction, p.channel_name))
        if t is None:
            invented += 1
            continue
        found.add((t.crossing_id, t.direction, p.channel_name))
        wrong_wheel += p.wheel != t.wheel
        offset_m = (p.first_sample_index + p.impact_index - t.sample_index) / run_.fs * t.speed_mps
        errors.append(offset_m)
        fused.append(p.impact_distance_m - p.alignment_shift_m - (t.distance_from_nose_m + offset_m))
        sigmas.append(p.position_sigma_m)
        for fl in p.flags:
            flags[fl] = flags.get(fl, 0) + 1
    vertical = {c.name for c in run_.channels if c.axis == 'vertical'}
    expected = {k for k in truth if k[2] in vertical}
    directions = {c.id: c.orientation for c in run_.sc.crossings}
    wrong_dir = sum(p.direction != directions.get(p.crossing_id, p.direction) for p in passages)
    return dict(seed=run_.sc.seed, truth=len(expected), passages=len(passages), found=len(found & expected),
                missed=len(expected - found), invented=invented, wrong_direction=wrong_dir,
                wrong_wheel=wrong_wheel, incomplete=sum(not p.complete for p in passages), flags=flags,
                errors=np.array(errors), fused=np.array(fused), sigmas=np.array(sigmas),
                status=loc.status(), elapsed_s=elapsed, duration_s=run_.duration_s,
                crossing_passes=len({(k[0], k[1]) for k in expected}))


def report(r: dict, scale_truth: float | None) -> bool:
    e, s = r['errors'], r['status']
    print(f"seed {r['seed']}: {r['crossing_passes']} crossing passes ({r['truth']} wheel windows expected), "
          f"{r['duration_s']:.0f} s simulated in {r['elapsed_s']:.1f} s")
    print(f"  found {r['found']}/{r['truth']}, missed {r['missed']}, invented {r['invented']}, "
          f"wrong direction {r['wrong_direction']}, wrong wheel {r['wrong_wheel']}")
    print(f"  impact origin error [m]: mean {e.mean():+.4f}, std {e.std():.4f}, max |e| {np.abs(e).max():.4f}")
    fz = r['fused']
    print(f"  fused position error at the crossings before refinement [m]: rms {np.sqrt(np.mean(fz ** 2)):.3f}, "
          f"max |e| {np.abs(fz).max():.3f}; |e| <= 3 sigma for {np.mean(np.abs(fz) <= 3 * r['sigmas']):.0%}; "
          f"sigma median {np.median(r['sigmas']):.2f} m, max {r['sigmas'].max():.2f} m")
    truth = f' (truth {scale_truth:.5f})' if scale_truth else ''
    print(f"  incomplete {r['incomplete']} (flags {r['flags']}); fixes accepted {s['fixes_accepted']}, "
          f"rejected {s['fixes_rejected']}, filter resets {s['filter_resets']}, impact feedback "
          f"{s['impact_feedback_updates']}, odometer scale {s['odometer_scale']:.5f}{truth}")
    return (r['missed'] == 0 and r['invented'] == 0 and r['wrong_direction'] == 0
            and bool(np.abs(e).max() <= 0.05))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--crossings', type=int, default=12)
    ap.add_argument('--speed', type=float, default=15.0, help='line speed [m/s] (thesis: 28-36 km/h)')
    ap.add_argument('--seeds', type=int, nargs='+', default=[1, 2, 3])
    ap.add_argument('--outage-start', type=float, default=120.0, help='60 s outage starts at [s]')
    ap.add_argument('--gps-correlation', type=float, default=0.0,
                    help='Gauss-Markov correlation time of the 3 m GPS error [s] (0: white)')
    ap.add_argument('--bridge', metavar='SCENARIO_YAML', help='score a crossing_sim_bridge scenario instead')
    args = ap.parse_args()
    if args.bridge:
        r = run_bridge(args.bridge)
        ok = report(r, None)
        print('target (all found, none invented, direction right, |origin error| <= 0.05 m):',
              'MET' if ok else 'NOT MET')
        return
    all_e = []
    ok = True
    for seed in args.seeds:
        r = run(seed, args.crossings, args.speed, args.outage_start, args.gps_correlation)
        all_e.append(r['errors'])
        ok &= report(r, 1 / 1.005)
    e = np.concatenate(all_e)
    print(f"all seeds: {e.size} windows, origin error mean {e.mean():+.4f} m, std {e.std():.4f} m, "
          f"95% |e| {np.percentile(np.abs(e), 95):.4f} m, max |e| {np.abs(e).max():.4f} m")
    print('target (all found, none invented, direction right, |origin error| <= 0.05 m):',
          'MET' if ok else 'NOT MET')


if __name__ == '__main__':
    main()
