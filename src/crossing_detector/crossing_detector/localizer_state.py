"""State of the localizer core (`localizer.Localizer`): the passage flags, a fired passage waiting
for its ABA (`Pending`, with the fused state it is placed from) and the counters of `status`."""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from .pass_trigger import Triggered

if TYPE_CHECKING:
    from .localizer import Localizer

FLAGS = ('missing_samples', 'clipped', 'truncated', 'position_uncertain', 'impact_not_found', 'passed_before_fix')
#: informational: the window is still complete (`standstill_cut`: the samples of a stand-still
#: inside it were left out, keeping `standstill_keep_s` at either end)
INFO_FLAGS = ('standstill_cut',)
INPUT_KINDS = ('tacho', 'fix', 'vel', 'aba')   # by queue rank


@dataclass
class Pending:
    """A fired passage waiting for its ABA, with the fused state when it fired: the window is
    placed from this snapshot, so when the ABA blocks happen to arrive does not matter."""
    trig: Triggered
    motion_sign: int
    trigger_ns: int
    position_en: np.ndarray
    P: np.ndarray
    odometer_m: float
    distance_scale: float
    trusted: bool                 # `PositionFilter.trusted` when it fired
    before_fix: bool = False      # passed before the first fix, placed back along the odometer
    at_nose_m: float | None = None   # ... then: the odometer when the antenna passed the nose tip
    since_ns: int = 0             # its window takes samples from here (the latest reversal) ...
    until_ns: int | None = None   # ... to here (fired when the coach turned back: the reversal)
    retraced: bool = False        # placed by re-tracing the track after a large correction (`retrace`)


@dataclass
class LocalizerStats:
    passages: int = 0
    incomplete: int = 0
    without_aba: int = 0           # crossings passed while no ABA channel was known
    no_nose_channel: int = 0       # crossings whose nose rail has no instrumented vertical channel
    feedback: int = 0              # impacts used to correct the position
    before_fix: int = 0            # crossings passed before the first fix (placed back when it came)
    retraced: int = 0              # crossings found by re-tracing the track after a large correction
    fixes_no_fix: int = 0          # NavSatFix with status NO_FIX
    inputs: dict[str, int] = field(default_factory=lambda: dict.fromkeys(INPUT_KINDS, 0))   # received


def status(loc: Localizer) -> dict[str, Any]:
    """What `Localizer.status` reports: the inputs, the filter, the passages, the ring."""
    f = loc.filter
    return {
        'initialized': f.initialized,
        'outage_s': f.outage_s(),
        'position_sigma_m': f.sigma_along_m(f.motion_heading_rad) if f.initialized else math.inf,
        'odometer_scale': f.scale if f.initialized else math.nan,
        'odometer_source': f.source or 'none',
        'fixes_accepted': f.stats.fixes_accepted,
        'fixes_rejected': f.stats.fixes_rejected,
        'fixes_no_fix': loc.stats.fixes_no_fix,
        'filter_resets': f.stats.resets,
        'heading_resets': f.stats.heading_resets,
        'gps_jumps': f.stats.jumps,
        'position_trusted': f.trusted,
        'passages': loc.stats.passages,
        'incomplete_passages': loc.stats.incomplete,
        'passed_without_aba': loc.stats.without_aba,
        'passed_without_nose_channel': loc.stats.no_nose_channel,
        'passed_before_fix': loc.stats.before_fix,
        'passed_retraced': loc.stats.retraced,
        'impact_feedback_updates': loc.stats.feedback,
        'pending': len(loc._pending),
        'aba_gaps': loc.ring.gaps,
        'aba_standstill_dropped_s': loc.ring.dropped_samples / loc.ring.sample_rate_hz if len(loc.ring) else 0.0,
        'register_crossings': len(loc.register),
        'register_warnings': len(loc.register.warnings),
        **{f'inputs_{kind}': n for kind, n in loc.stats.inputs.items()},
    }
