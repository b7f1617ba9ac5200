"""Print the reduced FE model against the thesis, side by side (issues 8 and 21 validation table).

    python benchmarks/validation_table.py [--params FILE.yaml]

SAWP and global wavelet power come from the detector core (crossing_detector.assess.sawp_curves,
crossing_detector.cwt), so the numbers are those the onboard chain would compute. Every row
carries the numbers it is checked on: `validation_rows()` returns them, and
test/test_validation_table.py keeps each inside its thesis range widened by the row's stated
tolerance (0 when the model is inside; otherwise the reason is the row's note and docs/fe-model.md).
"""
from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass

import numpy as np

from crossing_detector import cwt, rules
from crossing_detector.assess import (DetectorConfig, assess_window, crest_lag_bound_samples, nominal_gamma,
                                      sawp_curves)
from crossing_sim_bridge.geometry import CrossingProfile, state_geometry, transfer_position_m
from crossing_sim_bridge.synthesis import load_params_file, merge_params, synthesize_passage

FS = 25600.0
KMH = 1 / 3.6
GWPS_HALF_S = 0.028          # thesis 4.3.1: GWPS over -28..28 ms around the impact
# thesis chapter 2 geometry: 167 kN at 21 m/s needs ~12 mrad of total dip angle (fe-model findings)
CH2_GEOMETRY = {'geometry': {'wing_slope_rad': 4.0e-3, 'nose_slope_rad': 8.5e-3,
                             'nose_tip_depth_m': 2.75e-3}}
# thesis 3.3.2 geometry: 97 kN at 40 km/h needs ~3.4 mrad (transfer kept at ~0.24 m)
CH3_GEOMETRY = {'geometry': {'wing_slope_rad': 1.0e-3, 'nose_slope_rad': 2.4e-3,
                             'nose_tip_depth_m': 0.72e-3}}


@dataclass
class Row:
    quantity: str
    thesis: str
    model: str
    note: str = ''
    values: tuple[float, ...] = ()   # the model numbers checked
    lo: float = float('-inf')         # thesis range for each of them
    hi: float = float('inf')
    tol: float = 0.0                  # allowed relative distance outside the range (its reason: note)
    gap: bool = False                 # not reproduced by the model (PEAK_GAPS; its reason: note)

    def inside(self) -> bool:
        lo = self.lo - self.tol * abs(self.lo) if math.isfinite(self.lo) else self.lo
        hi = self.hi + self.tol * abs(self.hi) if math.isfinite(self.hi) else self.hi
        return all(lo <= v <= hi for v in self.values)


def pct(a: float, b: float) -> float:
    return (a / b - 1.0) * 100.0


def peaks_in(peaks: list[float], lo: float, hi: float) -> float:
    """The peak nearest the band [lo, hi] (a value inside it if there is one); nan if there is none."""
    return min(peaks, key=lambda p: 0.0 if lo <= p <= hi else min(abs(p - lo), abs(p - hi)), default=math.nan)


#: rows the model misses by more than 15 % (issue 21), with the reason (docs/fe-model.md)
GROWTH_GAPS = {
    ('trailing', 'first'): (0.35, '; tol 35 %: the band-1 response is linear in a contact force whose '
                                  'dynamic part grows like V^1.15; the thesis implies V^1.75 (docs)'),
}


#: GWPS band peaks the model does not have at all, with the reason (docs/fe-model.md): kept in the
#: table as not reproduced rather than read off a ripple (on the uniform-shape model the 36 km/h
#: facing "peak" at 472 Hz stood 0.1 % above the skirt of the 257 Hz one)
PEAK_GAPS = {
    ('facing', 36.0): 'not reproduced: no GWPS peak above band 1 (band 2 is a shoulder of the 257 Hz '
                      'peak; at 28 km/h 0.8 % prominence; docs)',
}


def gwps(aba: np.ndarray, centre: int, dj: float = 1 / 24) -> tuple[np.ndarray, np.ndarray]:
    f = cwt.band_frequencies_hz(150.0, 800.0, dj)
    w = cwt.cwt(aba.astype(float), FS, cwt.frequency_to_scale_s(f))
    n = int(GWPS_HALF_S * FS)
    return f, cwt.global_wavelet_power(w[:, centre - n:centre + n])


def band_peak(f: np.ndarray, g: np.ndarray, lo: float, hi: float) -> tuple[float, float]:
    sel = (f >= lo) & (f <= hi)
    k = np.argmax(g[sel])
    return float(f[sel][k]), float(g[sel][k])


def top_peaks(f: np.ndarray, g: np.ndarray, n: int = 2) -> list[float]:
    idx = [k for k in range(1, f.size - 1) if g[k] >= g[k - 1] and g[k] >= g[k + 1]]
    return sorted(float(f[k]) for k in sorted(idx, key=lambda k: -g[k])[:n])


#: the thesis's type-2 peak, 1.8, was measured at 26-28 km/h (5.3.1); the model's at 28 km/h is within
#: 15 % of it (the 548 Hz mode's shape along the nose, docs/fe-model.md). At other speeds the thesis
#: gives no value: the row checks that the type-2 rule (a second position >= 0.3, 5.3.3) still holds
TYPE2_PEAK_KMH = 28.0
TYPE2_PEAK_TOL = 0.15
#: speeds and directions where the crest of a type-2-only passage must stay at the landing (thesis
#: 5.3.1-5.3.2: 26-28 km/h; chapter 4: 28-36 km/h; the shipped routes: 26-40 km/h)
CREST_SPEEDS_KMH = (26.0, 28.0, 31.0, 36.0, 40.0)

#: speeds of the one-band-2-position check on nominal passages (the routes run 20-45 km/h)
NOMINAL_SPEEDS_KMH = (20.0, 24.0, 28.0, 32.0, 36.0, 40.0, 45.0)


def second_band2_position(aba: np.ndarray, cfg: DetectorConfig) -> float:
    """SAWP[460,650] / gamma of the highest distinct band-2 position other than the impact's in a
    nominal passage, gamma its own (the detector's type-2 candidate, thesis 5.3.3; 0 if none)."""
    a = assess_window(aba, FS, nominal_gamma(aba, FS, cfg), cfg)
    sep = int(round(cfg.type2_min_separation_s * FS))
    return rules.type2_candidate(a.sawp_band2, a.crest_index, sep, cfg.type2_min_prominence_ratio)


def transfer_m(params: dict | None, state: str) -> float:
    """Where the wheel transfers from the wing rail to the nose in a state (the initial nose contact)."""
    prm = merge_params(params)
    return transfer_position_m(state_geometry(state, CrossingProfile(**prm['geometry']), prm['states']))


def crest_lag_ms(state: str, kmh: float, direction: str, params: dict | None, cfg: DetectorConfig) -> float:
    """Where the detector puts its SAWP[band1] crest (the values "at the impact" are read there) in a
    passage of `state`, relative to the impact [ms], with gamma from the nominal passage."""
    gamma = nominal_gamma(synthesize_passage('nominal', kmh * KMH, direction, params).aba_mps2, FS, cfg)
    r = synthesize_passage(state, kmh * KMH, direction, params)
    return (assess_window(r.aba_mps2, FS, gamma, cfg).crest_index - r.impact_index) / FS * 1e3


def second_peak(a) -> float:
    """The highest extra band-2 position of an assessment (arrow B; nan if there is none)."""
    return max((float(a.sawp_band2[i]) for i in a.type2_indices), default=float('nan'))


def rise_time_ms(r, params: dict | None) -> float:
    """Time from the wheel reaching the wing-to-nose transfer (first nose contact in the thesis's
    3-D model, 2.4.1) to the peak contact force."""
    geom = CrossingProfile(**merge_params(params)['geometry'])
    s_transfer = transfer_position_m(geom)
    j = int(np.argmin(np.abs(r.wheel_position_m - s_transfer)))
    return (r.impact_index - j) / FS * 1e3


def validation_rows(base: dict | None = None) -> list[Row]:
    """Every row of the table, model against thesis (about 40 passages: 20-60 s)."""
    merge_params(base)                                    # fail early on a bad file
    cfg = DetectorConfig()
    rows: list[Row] = []

    def run(state, kmh, direction='facing', params=base, mps=None):
        return synthesize_passage(state, mps if mps else kmh * KMH, direction, params)

    # contact force
    r21 = run('nominal', None, mps=21.0)
    rows.append(Row('peak nose contact force, 21 m/s facing', '167.1 kN (2.0x static)',
                    f'{r21.peak_force_n / 1e3:.1f} kN ({r21.peak_force_n / r21.static_load_n:.2f}x)',
                    'nominal geometry (3+7 mrad dip); 2-D contact, no lateral shift onto the nose',
                    (r21.peak_force_n / 1e3,), 167.1, 167.1, 0.15))
    rise = rise_time_ms(r21, base)
    rows.append(Row('  rise to the peak', 'within 2 ms', f'{rise:.2f} ms', 'from the transfer point to the peak',
                    (rise,), 0.0, 2.0))
    ch2 = merge_params(base)
    ch2['geometry'].update(CH2_GEOMETRY['geometry'])
    r21b = synthesize_passage('nominal', 21.0, 'facing', ch2)
    rows.append(Row('  same, chapter-2 geometry (4+8.5 mrad)', '167.1 kN',
                    f'{r21b.peak_force_n / 1e3:.1f} kN, rise {rise_time_ms(r21b, ch2):.2f} ms',
                    'steeper transfer the thesis ch. 2 implies', (r21b.peak_force_n / 1e3,), 167.1, 167.1, 0.15))
    r40 = run('nominal', 40.0)
    rows.append(Row('peak contact force, 40 km/h nominal', '97 kN (3.3.2)', f'{r40.peak_force_n / 1e3:.1f} kN',
                    'tol 30 %: one geometry cannot give both chapters\' forces (ch.-3 geometry below)',
                    (r40.peak_force_n / 1e3,), 97.0, 97.0, 0.30))
    ch3 = merge_params(base)
    ch3['geometry'].update(CH3_GEOMETRY['geometry'])
    r40b = synthesize_passage('nominal', 40.0 * KMH, 'facing', ch3)
    rows.append(Row('  same, chapter-3 geometry (1+2.4 mrad)', '97 kN', f'{r40b.peak_force_n / 1e3:.1f} kN',
                    'shallower transfer the thesis 3.3.2 implies', (r40b.peak_force_n / 1e3,), 97.0, 97.0, 0.15))
    r40t1 = run('type1', 40.0)
    rows.append(Row('peak contact force, 40 km/h degraded', '104 kN (3.3.2 serviced)',
                    f'{r40t1.peak_force_n / 1e3:.1f} kN (type1)', 'tol 40 %: the nominal geometry choice, above',
                    (r40t1.peak_force_n / 1e3,), 104.0, 104.0, 0.40))
    rows.append(Row('impact position after the nose tip', '0.23-0.26 m (2.3, 3.3.2)',
                    f'{r21.impact_position_m:.3f} m @21 m/s, {r40.impact_position_m:.3f} m @40 km/h',
                    'peak force; the load reaches the nose a few mm earlier',
                    (r21.impact_position_m, r40.impact_position_m), 0.23, 0.26, 0.05))
    rows.append(Row('  type 1 (serviced) impact position', '0.261 m (3.3.2)', f'{r40t1.impact_position_m:.3f} m',
                    'peak force; the nominal model lands 0.02 m later than the 3-D model (0.25 vs 0.23 m)',
                    (r40t1.impact_position_m,), 0.261, 0.261, 0.15))
    shift_mm = 1e3 * (transfer_m(base, 'type1') - transfer_m(base, 'nominal'))
    rows.append(Row('  type 1 shift of the initial contact', '+31 mm (3.3.2: 0.230 -> 0.261 m)',
                    f'{shift_mm:+.1f} mm', 'wheel transfer; the effective nose loss is fitted to it (docs)',
                    (shift_mm,), 31.0, 31.0, 0.15))

    # bands and their growth with speed, per direction (4.3.1, 4.3.2)
    res = {}
    for direction in ('facing', 'trailing'):
        for kmh in (28.0, 36.0):
            r = run('nominal', kmh, direction)
            f, g = gwps(r.aba_mps2, r.impact_index)
            res[direction, kmh] = (r, f, g)
    bands = {'facing': ((265, 305), (510, 600), '4.3.1'), 'trailing': ((240, 290), (505, 545), '4.3.2')}
    for direction in ('facing', 'trailing'):
        (l1, h1), (l2, h2), sec = bands[direction]
        for kmh in (28.0, 36.0):
            _, f, g = res[direction, kmh]
            pk = top_peaks(f, g, 3)
            p1 = peaks_in(pk, l1, h1)
            p2 = peaks_in([p for p in pk if p > h1], l2, h2)     # the second band's: above the first
            gap = PEAK_GAPS.get((direction, kmh))
            model = f'{p1:.0f} and {p2:.0f} Hz' if math.isfinite(p2) else f'{p1:.0f} Hz, none above'
            rows.append(Row(f'GWPS peaks 150-800 Hz, {kmh:.0f} km/h {direction}',
                            f'{l1}-{h1} and {l2}-{h2} Hz ({sec})', model,
                            gap or 'tol 5 % / 10 %: the hammer-test modes sit at 265 and 490 Hz', (p1,), l1, h1, 0.05))
            rows.append(Row('', '', '', '', (p2,), l2, h2, 0.10, gap=gap is not None))
    growth = {('facing', 'first'): (54, 60), ('facing', 'second'): (93, 107),
              ('trailing', 'first'): (127, 165), ('trailing', 'second'): (73, 83)}
    for (direction, name), (lo, hi) in growth.items():
        b = (230, 350) if name == 'first' else (460, 650)
        _, g28 = band_peak(res[direction, 28.0][1], res[direction, 28.0][2], *b)
        _, g36 = band_peak(res[direction, 36.0][1], res[direction, 36.0][2], *b)
        tol, why = GROWTH_GAPS.get((direction, name), (0.15, ''))
        rows.append(Row(f'GWPS increase 28->36 km/h, {direction}, {name} band', f'+{lo}-{hi} %',
                        f'{pct(g36, g28):+.0f} %', f'band peak in {b[0]}-{b[1]} Hz' + why, (pct(g36, g28),),
                        lo, hi, tol))
    for kmh in (28.0, 36.0):
        _, g1f = band_peak(res['facing', kmh][1], res['facing', kmh][2], 230, 350)
        _, g1t = band_peak(res['trailing', kmh][1], res['trailing', kmh][2], 230, 350)
        rows.append(Row(f'facing / trailing, first band GWPS, {kmh:.0f} km/h', '2.29-3.27x (+129-227 %, 4.3.2)',
                        f'{g1f / g1t:.2f}x', '', (g1f / g1t,), 2.29, 3.27, 0.15))
    # one band-2 position per nominal passage, either direction (thesis 5.3.3: its type-2 rule, a
    # second position >= 0.3 x gamma, applies to both directions)
    for direction in ('facing', 'trailing'):
        worst, at = 0.0, 0.0
        for kmh in NOMINAL_SPEEDS_KMH:
            pos = second_band2_position(run('nominal', kmh, direction).aba_mps2, cfg)
            if pos >= worst:
                worst, at = pos, kmh
        rows.append(Row(f'nominal {direction}, second band-2 position, 20-45 km/h', 'none >= 0.3 (5.3.3)',
                        f'{worst:.2f} (at {at:.0f} km/h)', 'the detector\'s distinct positions; largest over '
                        + ', '.join(f'{v:.0f}' for v in NOMINAL_SPEEDS_KMH) + ' km/h', (worst,), 0.0, 0.3))
    r36 = res['facing', 36.0][0]
    win = slice(r36.impact_index - int(0.028 * FS), r36.impact_index + int(0.028 * FS))
    amp = float(np.abs(r36.aba_mps2[win]).max())
    rows.append(Row('VABA peak amplitude, 36 km/h facing', '100-146 m/s^2 (4.3.3)', f'{amp:.0f} m/s^2', '',
                    (amp,), 100.0, 146.0, 0.15))

    # degradation states, SAWP normalized by the nominal gamma at the same speed (5.3.2, 5.4.2); the
    # thesis's degraded crossing carries both types (5.2.2): the type-1 geometry with the irregularity
    both = merge_params(base)
    both['states']['type1'].update({k: v for k, v in both['states']['type2'].items()
                                    if k.startswith('irregularity')})
    for kmh in (28.0, 36.0):
        nom = run('nominal', kmh)
        gamma = nominal_gamma(nom.aba_mps2, FS, cfg)
        a = {st: assess_window(run(st, kmh).aba_mps2, FS, gamma, cfg)
             for st in ('type1', 'type2', 'repaired')}
        a['degraded'] = assess_window(synthesize_passage('type1', kmh * KMH, 'facing', both).aba_mps2, FS, gamma, cfg)
        an = assess_window(nom.aba_mps2, FS, gamma, cfg)
        rows.append(Row(f'nominal SAWP at impact, {kmh:.0f} km/h', '[230,350] = 1, [460,650] > 0.3 (5.4.2)',
                        f'{an.sawp_band1_at_impact:.2f}, {an.sawp_band2_at_impact:.2f}',
                        'band 2 below the type-1 rule 0.6', (an.sawp_band2_at_impact,), 0.3, 0.6))
        t1 = a['type1']
        d1, d2 = pct(t1.sawp_band1_at_impact, 1.0), pct(t1.sawp_band2_at_impact, an.sawp_band2_at_impact)
        rows.append(Row(f'type 1 SAWP change at impact, {kmh:.0f} km/h', '+121 % and +631 % (5.3.2)',
                        f'{d1:+.0f} % and {d2:+.0f} %', f'detected: {t1.type1_detected}; same direction and order',
                        (d1 / 121.0, d2 / 631.0), 1.0, 1.0, 0.6))
        t2 = a['type2']
        peak = second_peak(t2)
        if kmh == TYPE2_PEAK_KMH:
            rows.append(Row(f'type 2 second [460,650] peak, {kmh:.0f} km/h', '1.8 (5.3.2, at 26-28 km/h)',
                            f'{peak:.2f}', f'detected: {t2.type2_detected}', (peak,), 1.8, 1.8, TYPE2_PEAK_TOL))
        else:
            rows.append(Row(f'type 2 second [460,650] peak, {kmh:.0f} km/h', 'no value (1.8 measured at 26-28 km/h); '
                            'rule: >= 0.3 (5.3.3)', f'{peak:.2f}', f'detected: {t2.type2_detected}; model only',
                            (peak,), 0.3))
        dg, rp = a['degraded'], a['repaired']
        rows.append(Row(f'degraded (type 1 + type 2), {kmh:.0f} km/h', '+121 %, +631 %, arrow B 1.8 (5.3.2)',
                        f'{pct(dg.sawp_band1_at_impact, 1.0):+.0f} %, '
                        f'{pct(dg.sawp_band2_at_impact, an.sawp_band2_at_impact):+.0f} %, B {second_peak(dg):.2f}',
                        f'type1 {dg.type1_detected}, type2 {dg.type2_detected}'))
        rows.append(Row(f'  repaired vs that degraded, {kmh:.0f} km/h', '[230,350] similar, [460,650] -31 %, '
                        'B -15 % (5.4.2)',
                        f'{pct(rp.sawp_band1_at_impact, dg.sawp_band1_at_impact):+.0f} %, '
                        f'{pct(rp.sawp_band2_at_impact, dg.sawp_band2_at_impact):+.0f} %, '
                        f'B {pct(second_peak(rp), second_peak(dg)):+.0f} %',
                        f'type1 {rp.type1_detected}, type2 {rp.type2_detected}; '
                        'B: repaired irregularity at 0.48 m (docs)',
                        (pct(rp.sawp_band2_at_impact, dg.sawp_band2_at_impact),), -31.0, -31.0, 0.5))
    # a type-2-only crossing: the detector's crest (where "at the impact" is read) stays on the landing
    bound_ms = crest_lag_bound_samples(FS, cfg) / FS * 1e3
    lags = [crest_lag_ms('type2', kmh, d, base, cfg) for d in ('facing', 'trailing') for kmh in CREST_SPEEDS_KMH]
    rows.append(Row('type 2 only, detector crest after the impact', f'on the landing (0 to {bound_ms:.1f} ms)',
                    f'{min(lags):+.1f} to {max(lags):+.1f} ms', 'both directions at '
                    + ', '.join(f'{v:.0f}' for v in CREST_SPEEDS_KMH) + ' km/h', (min(lags), max(lags)), 0.0, bound_ms))

    # flat track: no spurious band energy from the moving load on the mesh
    flat = merge_params(base)
    flat['geometry'].update({'wing_slope_rad': 1e-9, 'nose_tip_depth_m': 1e-12, 'nose_slope_rad': 1e-9})
    flat['crossing_modes']['wing_shape_ratio'] = [1.0] * len(flat['crossing_modes']['frequencies_hz'])  # one body
    flat['contact'].update({k.replace('wing', 'nose'): v for k, v in flat['contact'].items() if k.startswith('wing')})
    worst = 0.0
    for kmh in (28.0, 32.0, 36.0, 40.0):
        gamma = nominal_gamma(run('nominal', kmh).aba_mps2, FS, cfg)
        b1, b2 = sawp_curves(synthesize_passage('nominal', kmh * KMH, 'facing', flat).aba_mps2, FS, cfg)
        inner = slice(2000, -2000)
        worst = max(worst, b1[inner].max() / gamma, b2[inner].max() / gamma)
    rows.append(Row('flat track, max SAWP / nominal gamma, 28-40 km/h', '0 (no crossing)', f'{worst:.4f}',
                    'V/L_e mesh line check', (worst,), 0.0, 0.01))
    return rows


def format_table(rows: list[Row]) -> list[str]:
    """Markdown lines; a row without a quantity continues the one before it (a second band)."""
    cells = [('quantity', 'thesis', 'model', 'note')] + [(r.quantity, r.thesis, r.model, r.note)
                                                         for r in rows if r.quantity]
    widths = [max(len(c[i]) for c in cells) for i in range(4)]
    out = ['| ' + ' | '.join(h.ljust(w) for h, w in zip(cells[0], widths)) + ' |',
           '|' + '|'.join('-' * (w + 2) for w in widths) + '|']
    out += ['| ' + ' | '.join(c.ljust(w) for c, w in zip(cell, widths)) + ' |' for cell in cells[1:]]
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument('--params', default=None, help='YAML model overrides')
    args = ap.parse_args(argv)
    rows = validation_rows(load_params_file(args.params) if args.params else None)
    print('\n'.join(format_table(rows)))
    outside = [r.quantity or '(second band of the row above)' for r in rows if not r.inside()]
    gaps = sum(r.gap for r in rows)
    print(f'\n{len(rows) - len(outside)} of {len(rows)} checks inside the thesis range (+ stated tolerance)'
          + (f'; outside: {", ".join(outside)}' if outside else '')
          + (f' ({gaps} of them not reproduced, PEAK_GAPS)' if gaps else ''))
    return 0


if __name__ == '__main__':
    sys.exit(main())
