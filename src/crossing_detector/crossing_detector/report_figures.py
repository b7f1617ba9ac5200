"""The figures of the crossing health report (matplotlib Agg, base64 PNG): thesis Figure 5.10 for
one window (ABA, wavelet power spectrum in 150-1500 Hz, SAWP of both bands against the thresholds
of 5.3.3, earlier runs overlaid as in Figure 5.12(b)) and the history of a crossing over runs."""
from __future__ import annotations

import base64
import io
import math
from collections import defaultdict
from typing import Sequence, cast

import numpy as np

from . import cwt as _cwt
from .assess import Assessment, DetectorConfig, assess_window
from .evaluation import ERROR, OK, STALE, WARN
from .health_db import HealthRecord
from .passage import Passage
from .report_history import HistoryRow, utc_text

WPS_BAND_HZ = (150.0, 1500.0)           # thesis 5.3.2, Figure 5.10(a)
PLOT_COLUMNS = 1200                      # time columns of the WPS picture
ZOOM_BEFORE_M, ZOOM_AFTER_M = 1.0, 1.5    # shown around the impact and the type 2 locations
LEVEL_COLOURS = {OK: '#2e7d32', WARN: '#ef6c00', ERROR: '#c62828', STALE: '#616161'}

def record_config(r: HealthRecord) -> DetectorConfig:
    """The detector configuration stored with a record (what its curves depend on)."""
    return DetectorConfig(band1_hz=cast(tuple[float, float], tuple(r.band1_hz)),   # stored as a (lo, hi) pair
                          band2_hz=cast(tuple[float, float], tuple(r.band2_hz)), dj=r.dj,
                          type1_band1_threshold=r.type1_band1_threshold,
                          type1_band2_threshold=r.type1_band2_threshold,
                          type2_band2_threshold=r.type2_band2_threshold)


def curves(p: Passage, r: HealthRecord) -> Assessment:
    """SAWP curves of the window, normalized with the record's gamma (raw when not calibrated)."""
    return assess_window(p.aba, p.sample_rate_hz, r.gamma if r.assessed else None, record_config(r),
                         impact_index=p.impact_index)


def wavelet_power_spectrum(p: Passage, dj: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(distance [m] per column, frequency [Hz] per row, power) on 150-1500 Hz, at most
    PLOT_COLUMNS columns (max over each group of samples, so short bursts stay visible)."""
    freqs = _cwt.band_frequencies_hz(*WPS_BAND_HZ, dj)
    power = _cwt.wavelet_power(_cwt.cwt(p.aba, p.sample_rate_hz, _cwt.frequency_to_scale_s(freqs)))
    step = max(1, int(math.ceil(p.aba.size / PLOT_COLUMNS)))
    n = (p.aba.size // step) * step
    power = power[:, :n].reshape(freqs.size, -1, step).max(axis=2)
    dist = p.distance_m[:n].reshape(-1, step).mean(axis=1)
    return dist, freqs, power


def png_base64(fig) -> str:
    """A matplotlib figure as a base64 PNG of 256 colours (the figure is closed): quantised, a
    scalogram is about 3.4x smaller than as an RGBA PNG and looks the same, which keeps the
    report (and the run bundle that carries it) small."""
    from PIL import Image
    buf = io.BytesIO()
    fig.savefig(buf, format='png', dpi=90, bbox_inches='tight', facecolor='white')
    import matplotlib.pyplot as plt
    plt.close(fig)
    with Image.open(buf) as rgba:
        paletted = rgba.convert('RGB').quantize(256, method=Image.Quantize.FASTOCTREE)
    out = io.BytesIO()
    paletted.save(out, format='PNG', optimize=True)
    return base64.b64encode(out.getvalue()).decode('ascii')


def window_figure(p: Passage, r: HealthRecord, overlays: Sequence[tuple[HealthRecord, Passage]]) -> str:
    """Thesis Figure 5.10 for one window (+ Figure 5.12(b) overlay of earlier runs); base64 PNG."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    a = curves(p, r)
    dist, freqs, power = wavelet_power_spectrum(p, r.dj)
    norm = r.gamma if r.assessed else 1.0
    fig, (ax_t, ax_w, ax_s) = plt.subplots(3, 1, figsize=(10, 9), sharex=True,
                                           gridspec_kw={'height_ratios': [1, 1.4, 1.2]})
    x_imp = float(p.distance_m[a.impact_index])
    ax_t.plot(p.distance_m, p.aba, lw=0.6, color='#1f3b73')
    ax_t.set_ylabel('ABA [m/s²]')
    ax_t.set_title(f'(a) ABA  {p.channel_name}, {p.wheel} wheel, {p.direction}, {p.speed_mps:.1f} m/s, '
                   f'{r.run_id}, {utc_text(r.stamp_ns)} UTC')
    mesh = ax_w.pcolormesh(dist, freqs, power / norm, shading='nearest', cmap='jet')
    ax_w.set_yscale('log')
    ax_w.set_ylim(*WPS_BAND_HZ)
    ax_w.set_yticks([150, 230, 350, 460, 650, 1000, 1500])
    ax_w.get_yaxis().set_major_formatter(matplotlib.ticker.ScalarFormatter())
    ax_w.minorticks_off()
    for lo, hi in (r.band1_hz, r.band2_hz):
        for f in (lo, hi):
            ax_w.axhline(f, color='white', lw=0.8, ls='--')
    ax_w.set_ylabel('frequency [Hz]')
    ax_w.set_title('(b) wavelet power spectrum ' + ('|W|²/γ' if r.assessed else '|W|² [(m/s²)²], not calibrated'))
    fig.colorbar(mesh, cax=ax_w.inset_axes([1.01, 0.0, 0.015, 1.0]))   # keeps the panels aligned
    b1 = f'{r.band1_hz[0]:g}-{r.band1_hz[1]:g} Hz'
    b2 = f'{r.band2_hz[0]:g}-{r.band2_hz[1]:g} Hz'
    for (old_r, old_p), ls in zip(overlays, (':', '-.', (0, (5, 2, 1, 2)))):
        old = curves(old_p, old_r)
        ax_s.plot(old_p.distance_m, old.sawp_band1, lw=1.0, ls=ls, color='#90a4ae')
        ax_s.plot(old_p.distance_m, old.sawp_band2, lw=1.0, ls=ls, color='#e57373',
                  label=f'{old_r.run_id} (earlier run, both bands)')
    ax_s.plot(p.distance_m, a.sawp_band1, lw=1.4, color='#1565c0', label=f'SAWP[{b1}]')
    ax_s.plot(p.distance_m, a.sawp_band2, lw=1.4, color='#c62828', label=f'SAWP[{b2}]')
    if r.assessed:
        ax_s.axhline(r.type1_band1_threshold, color='#1565c0', ls='--', lw=1,
                     label=f'type 1: band 1 ≥ {r.type1_band1_threshold:g}')
        ax_s.axhline(r.type1_band2_threshold, color='#c62828', ls='--', lw=1,
                     label=f'type 1: band 2 ≥ {r.type1_band2_threshold:g}')
        ax_s.axhline(r.type2_band2_threshold, color='#c62828', ls=':', lw=1.2,
                     label=f'type 2: band 2 ≥ {r.type2_band2_threshold:g}')
        ax_s.set_ylabel('normalized SAWP [-]')
    else:
        ax_s.set_ylabel('raw SAWP [(m/s²)²]')
    top = float(max(a.sawp_band1.max(), a.sawp_band2.max()))
    ax_s.annotate('A', (x_imp, top), xytext=(x_imp, top * 1.12), ha='center', fontweight='bold',
                  arrowprops=dict(arrowstyle='->'))
    for i in a.type2_indices:
        xb = float(p.distance_m[i])
        ax_s.annotate('B', (xb, float(a.sawp_band2[i])), xytext=(xb, top * 1.12), ha='center',
                      fontweight='bold', color='#c62828', arrowprops=dict(arrowstyle='->', color='#c62828'))
    ax_s.set_ylim(0, top * 1.3 if top > 0 else 1)
    marks = [x_imp] + [float(p.distance_m[i]) for i in a.type2_indices]
    lo, hi = float(p.distance_m.min()), float(p.distance_m.max())
    ax_s.set_xlim(max(lo, min(marks) - ZOOM_BEFORE_M), min(hi, max(marks) + ZOOM_AFTER_M))
    ax_s.set_xlabel('distance from the nose tip [m]')
    ax_s.set_title('(c) scale-averaged wavelet power' + ('' if r.assessed else ' (not calibrated: no thresholds)'))
    ax_s.legend(fontsize=7, loc='upper right', ncol=2)
    for ax in (ax_t, ax_w, ax_s):
        ax.axvline(x_imp, color='k', lw=0.6, alpha=0.5)
    return png_base64(fig)


def _or_nan(value: float | None) -> float:
    """A value to plot: a missing one is a gap in the line."""
    return math.nan if value is None else value


def history_figure(rows: Sequence[HistoryRow]) -> str:
    """SAWP at the impact per run, one line per direction / wheel, thresholds drawn; base64 PNG."""
    import matplotlib
    matplotlib.use('Agg')
    import matplotlib.pyplot as plt

    runs = list(dict.fromkeys(h.record.run_id for h in rows))
    fig, ax = plt.subplots(figsize=(10, 3.6))
    series: dict[tuple[str, str], list[HistoryRow]] = defaultdict(list)
    for h in rows:
        if h.record.assessed:
            series[(h.record.direction, h.record.wheel)].append(h)
    for (direction, wheel), hs in sorted(series.items()):
        x = [runs.index(h.record.run_id) for h in hs]
        ax.plot(x, [_or_nan(h.record.sawp_band1_at_impact) for h in hs], '-o', color='#1565c0',
                label=f'band 1, {direction} {wheel}')
        ax.plot(x, [_or_nan(h.record.sawp_band2_at_impact) for h in hs], '-s', color='#c62828',
                label=f'band 2, {direction} {wheel}')
        b = [(xi, h.record.type2_severity * h.record.type2_band2_threshold)
             for h, xi in zip(hs, x) if h.record.type2_detected and h.record.type2_severity is not None]
        if b:
            ax.plot(*zip(*b), 'v', color='#6a1b9a', ms=8, label=f'band 2 at B (type 2), {direction} {wheel}')
        for h, xi in zip(hs, x):
            ax.plot(xi, _or_nan(h.record.sawp_band1_at_impact), 'o', ms=11, mfc='none',
                    mec=LEVEL_COLOURS[h.record.level], mew=2)
    r0 = rows[-1].record
    ax.axhline(r0.type1_band1_threshold, color='#1565c0', ls='--', lw=1)
    ax.axhline(r0.type1_band2_threshold, color='#c62828', ls='--', lw=1)
    ax.axhline(r0.type2_band2_threshold, color='#c62828', ls=':', lw=1)
    ax.set_ylim(bottom=0)
    ax.set_xticks(range(len(runs)))
    ax.set_xticklabels(runs, rotation=20, fontsize=8)
    ax.set_ylabel('normalized SAWP at impact [-]')
    ax.set_title('history over runs (ring colour = level; dashed: type 1 thresholds, dotted: type 2)')
    if series:
        ax.legend(fontsize=7, loc='upper left')
    return png_base64(fig)
