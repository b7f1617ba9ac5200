"""Print the reduced FE model against the thesis, side by side (issue 8 validation table).

    python benchmarks/validation_table.py [--params FILE.yaml] [--markdown]

SAWP and global wavelet power come from the detector core (crossing_detector.assess.sawp_curves,
crossing_detector.cwt), so the numbers are those the onboard chain would compute.
"""
from __future__ import annotations

import argparse
import sys

import numpy as np

from crossing_detector import cwt
from crossing_detector.assess import DetectorConfig, assess_window, nominal_gamma, sawp_curves
from crossing_sim_bridge.geometry import CrossingProfile, transfer_position_m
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


def rise_time_ms(r, params: dict | None) -> float:
    """Time from the wheel reaching the wing-to-nose transfer (first nose contact in the thesis's
    3-D model, 2.4.1) to the peak contact force."""
    geom = CrossingProfile(**merge_params(params)['geometry'])
    s_transfer = transfer_position_m(geom)
    j = int(np.argmin(np.abs(r.wheel_position_m - s_transfer)))
    return (r.impact_index - j) / FS * 1e3


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument('--params', default=None, help='YAML model overrides')
    args = ap.parse_args(argv)
    base = load_params_file(args.params) if args.params else None
    merge_params(base)                                    # fail early on a bad file
    cfg = DetectorConfig()
    rows: list[tuple[str, str, str, str]] = []

    def run(state, kmh, direction='facing', params=base, mps=None):
        return synthesize_passage(state, mps if mps else kmh * KMH, direction, params)

    # contact force
    r21 = run('nominal', None, mps=21.0)
    rows.append(('peak nose contact force, 21 m/s facing', '167.1 kN (2.0x static)',
                 f'{r21.peak_force_n / 1e3:.1f} kN ({r21.peak_force_n / r21.static_load_n:.2f}x)',
                 'nominal geometry (3+7 mrad dip)'))
    rows.append(('  rise to the peak', 'within 2 ms', f'{rise_time_ms(r21, base):.2f} ms',
                 'from the transfer point to the peak'))
    ch2 = merge_params(base)
    ch2['geometry'].update(CH2_GEOMETRY['geometry'])
    r21b = synthesize_passage('nominal', 21.0, 'facing', ch2)
    rows.append(('  same, chapter-2 geometry (4+8.5 mrad)', '167.1 kN',
                 f'{r21b.peak_force_n / 1e3:.1f} kN, rise {rise_time_ms(r21b, ch2):.2f} ms',
                 'steeper transfer the thesis ch. 2 implies'))
    r40 = run('nominal', 40.0)
    rows.append(('peak contact force, 40 km/h nominal', '97 kN (3.3.2)', f'{r40.peak_force_n / 1e3:.1f} kN', ''))
    ch3 = merge_params(base)
    ch3['geometry'].update(CH3_GEOMETRY['geometry'])
    r40b = synthesize_passage('nominal', 40.0 * KMH, 'facing', ch3)
    rows.append(('  same, chapter-3 geometry (1+2.4 mrad)', '97 kN', f'{r40b.peak_force_n / 1e3:.1f} kN',
                 'shallower transfer the thesis 3.3.2 implies'))
    r40t1 = run('type1', 40.0)
    rows.append(('peak contact force, 40 km/h degraded', '104 kN (3.3.2 serviced)',
                 f'{r40t1.peak_force_n / 1e3:.1f} kN (type1)', ''))
    rows.append(('impact position after the nose tip', '0.23-0.26 m (2.3, 3.3.2)',
                 f'{r21.impact_position_m:.3f} m @21 m/s, {r40.impact_position_m:.3f} m @40 km/h', ''))
    rows.append(('  type 1 (serviced) impact position', '0.261 m (3.3.2)', f'{r40t1.impact_position_m:.3f} m', ''))

    # bands and their growth with speed, facing
    res = {}
    for kmh in (28.0, 36.0):
        r = run('nominal', kmh)
        f, g = gwps(r.aba_mps2, r.impact_index)
        res[kmh] = (r, f, g)
        rows.append((f'GWPS peaks 150-800 Hz, {kmh:.0f} km/h facing', '265-305 and 510-600 Hz (4.3.1)',
                     ' and '.join(f'{p:.0f}' for p in top_peaks(f, g)) + ' Hz', ''))
    for name, lo, hi, thesis in (('first', 230, 350, '+54-60 %'), ('second', 460, 650, '+93-107 %')):
        _, g28 = band_peak(res[28.0][1], res[28.0][2], lo, hi)
        _, g36 = band_peak(res[36.0][1], res[36.0][2], lo, hi)
        rows.append((f'GWPS increase 28->36 km/h, {name} band', thesis, f'{(g36 / g28 - 1) * 100:+.0f} %',
                     f'band peak in {lo}-{hi} Hz'))
    r36 = res[36.0][0]
    win = slice(r36.impact_index - int(0.028 * FS), r36.impact_index + int(0.028 * FS))
    rows.append(('VABA peak amplitude, 36 km/h facing', '100-146 m/s^2 (4.3.3)',
                 f'{np.abs(r36.aba_mps2[win]).max():.0f} m/s^2', ''))

    # trailing (4.3.2)
    rt = run('nominal', 36.0, 'trailing')
    ft, gt = gwps(rt.aba_mps2, rt.impact_index)
    rows.append(('GWPS peaks, 36 km/h trailing', '240-290 and 505-545 Hz (4.3.2)',
                 ' and '.join(f'{p:.0f}' for p in top_peaks(ft, gt)) + ' Hz', ''))
    _, g1f = band_peak(res[36.0][1], res[36.0][2], 230, 350)
    _, g1t = band_peak(ft, gt, 230, 350)
    rows.append(('  facing vs trailing, first band GWPS', '+129-227 %', f'{(g1f / g1t - 1) * 100:+.0f} %', ''))

    # degradation states, SAWP normalized by the nominal gamma at the same speed (5.3.2, 5.4.2)
    for kmh in (28.0, 36.0):
        nom = run('nominal', kmh)
        gamma = nominal_gamma(nom.aba_mps2, FS, cfg)
        a = {st: assess_window(run(st, kmh).aba_mps2, FS, gamma, cfg)
             for st in ('type1', 'type2', 'repaired')}
        an = assess_window(nom.aba_mps2, FS, gamma, cfg)
        rows.append((f'nominal SAWP at impact, {kmh:.0f} km/h', '[230,350] = 1, [460,650] > 0.3 (5.4.2)',
                     f'{an.sawp_band1_at_impact:.2f}, {an.sawp_band2_at_impact:.2f}', ''))
        t1 = a['type1']
        rows.append((f'type 1 SAWP change at impact, {kmh:.0f} km/h', '+121 % and +631 % (5.3.2)',
                     f'{(t1.sawp_band1_at_impact - 1) * 100:+.0f} % and '
                     f'{(t1.sawp_band2_at_impact / an.sawp_band2_at_impact - 1) * 100:+.0f} %',
                     f'detected: {t1.type1_detected}'))
        t2 = a['type2']
        peaks = [float(t2.sawp_band2[i]) for i in t2.type2_indices]
        rows.append((f'type 2 second [460,650] peak, {kmh:.0f} km/h', '1.8 (5.3.2)',
                     ', '.join(f'{p:.2f}' for p in peaks) or 'none', f'detected: {t2.type2_detected}'))
        rp = a['repaired']
        rp_peaks = [float(rp.sawp_band2[i]) for i in rp.type2_indices]
        d_b2 = (rp.sawp_band2_at_impact / t1.sawp_band2_at_impact - 1) * 100
        d_b1 = (rp.sawp_band1_at_impact / t1.sawp_band1_at_impact - 1) * 100
        d_p = (max(rp_peaks) / max(peaks) - 1) * 100 if rp_peaks and peaks else float('nan')
        rows.append((f'repaired vs degraded, {kmh:.0f} km/h', 'impact [230,350] similar, [460,650] -31 %, '
                     'type-2 peak -15 % (5.4.2)', f'{d_b1:+.0f} %, {d_b2:+.0f} %, {d_p:+.0f} %',
                     f'type1 {rp.type1_detected}, type2 {rp.type2_detected}'))

    # the thesis's degraded crossing carries both types (5.2.2): type 1 geometry + the irregularity
    both = merge_params(base)
    both['states']['type1'].update({k: v for k, v in both['states']['type2'].items()
                                    if k.startswith('irregularity')})
    for kmh in (28.0, 36.0):
        gamma = nominal_gamma(run('nominal', kmh).aba_mps2, FS, cfg)
        nom_b2 = assess_window(run('nominal', kmh).aba_mps2, FS, gamma, cfg).sawp_band2_at_impact
        deg = assess_window(synthesize_passage('type1', kmh * KMH, 'facing', both).aba_mps2, FS, gamma, cfg)
        rep = assess_window(run('repaired', kmh).aba_mps2, FS, gamma, cfg)
        pk_d = max((float(deg.sawp_band2[i]) for i in deg.type2_indices), default=float('nan'))
        pk_r = max((float(rep.sawp_band2[i]) for i in rep.type2_indices), default=float('nan'))
        rows.append((f'degraded (type 1 + type 2), {kmh:.0f} km/h', '+121 %, +631 %, arrow B 1.8 (5.3.2)',
                     f'{(deg.sawp_band1_at_impact - 1) * 100:+.0f} %, '
                     f'{(deg.sawp_band2_at_impact / nom_b2 - 1) * 100:+.0f} %, B {pk_d:.2f}',
                     f'type1 {deg.type1_detected}, type2 {deg.type2_detected}'))
        rows.append((f'  repaired vs that degraded, {kmh:.0f} km/h', '[230,350] similar, [460,650] -31 %, '
                     'B -15 % (5.4.2)',
                     f'{(rep.sawp_band1_at_impact / deg.sawp_band1_at_impact - 1) * 100:+.0f} %, '
                     f'{(rep.sawp_band2_at_impact / deg.sawp_band2_at_impact - 1) * 100:+.0f} %, '
                     f'B {(pk_r / pk_d - 1) * 100:+.0f} %', ''))

    # flat track: no spurious band energy from the moving load on the mesh
    flat = merge_params(base)
    flat['geometry'].update({'wing_slope_rad': 1e-9, 'nose_tip_depth_m': 1e-12, 'nose_slope_rad': 1e-9})
    worst = 0.0
    for kmh in (28.0, 32.0, 36.0, 40.0):
        gamma = nominal_gamma(run('nominal', kmh).aba_mps2, FS, cfg)
        b1, b2 = sawp_curves(synthesize_passage('nominal', kmh * KMH, 'facing', flat).aba_mps2, FS, cfg)
        inner = slice(2000, -2000)
        worst = max(worst, b1[inner].max() / gamma, b2[inner].max() / gamma)
    rows.append(('flat track, max SAWP / nominal gamma, 28-40 km/h', '0 (no crossing)', f'{worst:.4f}',
                 'V/L_e mesh line check'))

    widths = [max(len(r[i]) for r in rows + [('quantity', 'thesis', 'model', 'note')]) for i in range(4)]
    line = ' | '.join(h.ljust(w) for h, w in zip(('quantity', 'thesis', 'model', 'note'), widths))
    print('| ' + line + ' |')
    print('|' + '|'.join('-' * (w + 2) for w in widths) + '|')
    for r in rows:
        print('| ' + ' | '.join(c.ljust(w) for c, w in zip(r, widths)) + ' |')
    return 0


if __name__ == '__main__':
    sys.exit(main())
