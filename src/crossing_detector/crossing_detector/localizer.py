"""The localizer core (ROS-free): GPS + tachometer + ABA blocks in, aligned crossing passages out.

Thesis 5.2.1: every analysis starts from an ABA window whose origin is aligned with the
wheel-crossing impact; the GPS gives the position and the tachometer "ensures optimal positioning
of the ABA signals". The same `Localizer` runs in `localizer_node` and in `batch.localize_bag`.

Per passage (`passages.PassageTrigger` fires when the antenna is past the nose tip far enough
that the last instrumented wheel has run the whole window), for every vertical channel on the
nose rail (`passages.nose_channels`):

1. along-track distance of every buffered sample: the fused antenna position now, run back along
   the odometer, plus the axle box's offset from the antenna;
2. the impact is expected ``impact_offset_*_m`` past the nose tip (facing: the wheel lands on the
   nose about 0.23-0.26 m after its tip, thesis 2.4.2 / 3.3.2 / 5.2.2; trailing: it drops onto the
   wing rail about as far *before* the tip); `assess.locate_impact` (the landing's SAWP[230,350] crest,
   then its first major ABA peak) looks for it within +-``search_sigmas`` x the along-track sigma;
3. every distance is shifted so the found impact sits at the expected offset
   (``alignment_shift_m``) and the window ``[-window_before_m, window_after_m]`` around the nose tip
   is cut; ``impact_index`` points at the impact.

A window is never dropped: missing samples, clipping, a window not fully in the ring buffer, a
position sigma above the limit or an impact at the edge of its search range give
``complete=False`` with the reason in ``flags``.
"""
from __future__ import annotations

import math
from typing import Any, Callable, Iterable

import numpy as np

from aba_acquisition.channels import Block

from .fusion import SCALE, PositionFilter
from .geodesy import LocalPlane
from .impact_search import ImpactPrior
from .input_queue import InputQueue
from .localizer_config import DEFAULT_LOCALIZER_CONFIG, LocalizerConfig
from .localizer_records import FixInput, LocalizerInput, TachoInput, VelocityInput
from .localizer_state import FLAGS, INFO_FLAGS, INPUT_KINDS, LocalizerStats, Pending, status
from .passage import Passage
from .pass_trigger import RegisterPlane, PassageTrigger, nose_channels, wheel_positions_m
from .register import Register
from .retrace import Retracer
from . import tacho_kernel as tk
from .window import AbaRing

GPS_AFTER_ODOMETER_NS = 150_000_000   # > half the span of `OdometerHistory.rate_mps`
MAX_QUEUED = 20_000          # bound of the reorder queue (a stream stamped far ahead cannot grow it)
def _impact_tools() -> tuple[Callable[..., tuple[int, bool]], Callable, Callable[..., int]]:
    from .assess import locate_impact, sawp_band1, sawp_crest   # imported here: the detector core is heavier
    return locate_impact, sawp_band1, sawp_crest


class Localizer:
    """Feed input records (`feed`); each call returns the passages it finished."""

    def __init__(self, register: Register, config: LocalizerConfig = DEFAULT_LOCALIZER_CONFIG) -> None:
        self.register = register
        self.config = config
        lat0 = float(np.mean([c.lat_deg for c in register.crossings]))
        lon0 = float(np.mean([c.lon_deg for c in register.crossings]))
        self.plane = LocalPlane(lat0, lon0)
        self.geometry = RegisterPlane(register, self.plane)
        self.filter = PositionFilter(config.fusion)
        self.trigger = PassageTrigger(self.geometry, config.lateral_tolerance_m,
                                      config.max_heading_error_deg, config.rearm_m,
                                      config.fusion.min_curve_radius_m)
        self.retracer = Retracer(self.geometry, config.fusion, config.lateral_tolerance_m,
                                 config.max_heading_error_deg, config.rearm_m, config.position_sigma_limit_m)
        self.ring = AbaRing(config.buffer_s)
        self.stats = LocalizerStats()
        self._locate_impact, self._sawp_band1, self._sawp_crest = _impact_tools()
        self._pending: list[Pending] = []
        self.last_passage: Passage | None = None
        self._stream_ns = 0                   # latest stamp seen on any input
        self._tacho_seen_ns: int | None = None
        self._motion_sign = 1
        self._odo_ns = 0                      # stamp of the latest odometer reading
        self._turn_ns = 0                     # the latest reversal (its last edge before it)
        self._prev_turn_ns = 0                # the one before
        self._placed_back = False             # the crossings passed before the first fix were placed
        self._tacho_key_ns = 0                # newest tacho stamp fed (it may still wait in the queue)
        self._tacho_still = False             # the latest tacho reading processed said stand-still
        self._gps_odo_m = 0.0                 # distance integrated from GPS speed (no tacho)
        self._last_vel_ns: int | None = None
        self._lk = np.zeros(7)                # the trigger distance's constants (`tacho_kernel`)
        self._lk[[tk.L_WINDOW_AFTER, tk.L_SEARCH_SIGMAS, tk.L_MIN_SEARCH, tk.L_MAX_SEARCH, tk.L_OFFSET_FACING]] = [
            config.window_after_m, config.search_sigmas, config.min_search_m, config.max_search_m,
            config.impact_offset_facing_m]
        self._lk_channels: tuple = ()         # the ring's channels `_lk` was set for
        # the step's arrays in two buffers (`tacho_kernel.pack`: one argument each)
        self._step_buffers = tk.pack([*self.filter.kernel_slots(), *self.trigger.state.slots(), (self, '_lk')])
        self._queue = InputQueue(len(INPUT_KINDS), int(config.stream_silence_s * 1e9), MAX_QUEUED)

    # ---- inputs -------------------------------------------------------------------------------
    # Inputs wait in an `InputQueue` and are processed in stamp order: ABA blocks by the time their
    # last sample is complete, GPS fixes and velocity once the odometer has run
    # `GPS_AFTER_ODOMETER_NS` past their stamp, so their latency correction and speed comparison
    # see the odometer around them.
    def feed(self, record: LocalizerInput) -> list[Passage]:
        """One input record (`localizer_records`); returns the passages it finished."""
        if record is None:
            raise TypeError('not a localizer input record: None')
        return self.feed_all((record,))

    def feed_all(self, records: Iterable[LocalizerInput | None]) -> list[Passage]:
        """`feed` for each record (None: skipped); returns the passages they finished."""
        out: list[Passage] = []
        push, counts = self._queue.push, self.stats.inputs
        for record in records:
            if record is None:
                continue
            kind = type(record)
            if kind is TachoInput:
                key, rank = record.stamp_ns, 0
                if key > self._tacho_key_ns:
                    self._tacho_key_ns = key
            elif kind is FixInput:
                key, rank = record.stamp_ns + GPS_AFTER_ODOMETER_NS, 1
            elif kind is VelocityInput:
                key, rank = record.stamp_ns + GPS_AFTER_ODOMETER_NS, 2
            elif isinstance(record, Block):
                key, rank = record.stamp_ns + int(round(record.n_samples * 1e9 / record.sample_rate_hz)), 3
            else:
                raise TypeError(f'not a localizer input record: {record!r}')
            counts[INPUT_KINDS[rank]] += 1
            released = push(int(key), rank, record)
            if released:
                out += self._process(released)
        return out

    def flush(self) -> list[Passage]:
        """End of input: process the queue, emit what is pending (flagged truncated if its data
        never came)."""
        out = self._process(self._queue.release(None))
        out += [p for pend in self._pending for p in self._extract(pend)]
        self._pending.clear()
        return out

    def _process(self, released: Iterable[tuple[int, Any]]) -> list[Passage]:
        out: list[Passage] = []
        for rank, record in released:
            if rank == 0:
                out += self._tacho(record)
            elif rank == 1:
                self._fix(record)
            elif rank == 2:
                out += self._velocity(record)
            else:
                out += self._block(record)
        return out

    def _tacho(self, r: TachoInput) -> list[Passage]:
        self._stream_ns = max(self._stream_ns, r.stamp_ns)
        self._tacho_seen_ns = self._stream_ns
        self._tacho_still = r.speed_mps == 0.0
        return self._odometer_step(r.stamp_ns, r.distance_m, r.direction, r.speed_mps, 'tacho')

    def _odometer_step(self, stamp_ns: int, distance_m: float, direction: int, speed_mps: float | None,
                       source: str) -> list[Passage]:
        """One odometer reading in one compiled call (`tacho_kernel.step`: the filter's odometer and
        prediction, the trigger distance, `PassageTrigger.step`); a passage fired waits for its ABA."""
        f = self.filter
        if source != f.source:
            f.use_source(source)
        code = tk.step(f.x, f.P, *self._step_buffers, stamp_ns, float(distance_m), direction,
                       math.nan if speed_mps is None else float(speed_mps), source != 'gps', f.initialized,
                       self._motion_sign)
        if code & tk.OUT_OF_ORDER:
            f.stats.out_of_order_odometer += 1
        if code & tk.TURNED:                 # a reversal: at the previous odometer edge
            self._motion_sign, self._prev_turn_ns, self._turn_ns = f.motion_sign, self._turn_ns, self._odo_ns
        self._odo_ns = stamp_ns
        out = self._fired(code // tk.FIRED, stamp_ns) if code >= tk.FIRED else []
        return out + self._emit_ready(stamp_ns) if self._pending and f.initialized else out

    def _fired(self, n: int, stamp_ns: int) -> list[Passage]:
        """The `n` passages the step fired wait for their ABA (`Pending`, the state now)."""
        f, out = self.filter, []
        for trig in self.trigger.fired(n):
            if len(self._pending) >= max(8, len(self.register)):   # bounded: emit, never drop
                out.extend(self._extract(self._pending.pop(0)))
            back = trig.on_reversal
            self._pending.append(Pending(trig, -f.motion_sign if back else f.motion_sign, int(stamp_ns),
                                          f.position_en, f.P.copy(), f.odometer_m, f.distance_scale, f.trusted,
                                          since_ns=self._since_ns(back), until_ns=self._turn_ns if back else None))
            self.retracer.fired(stamp_ns, f.odometer_m, trig)
        return out

    def _since_ns(self, before_turn: bool) -> int:
        """Where a window's samples start: the reversal before the latest (a passage of the run
        that ended at the latest) or the latest one."""
        return self._prev_turn_ns if before_turn else self._turn_ns

    def _fix(self, r: FixInput) -> None:
        self._stream_ns = max(self._stream_ns, r.stamp_ns)
        if not r.has_fix or not (math.isfinite(r.lat_deg) and math.isfinite(r.lon_deg)):
            self.stats.fixes_no_fix += 1
            return
        e, n = self.plane.to_en(r.lat_deg, r.lon_deg)
        cov = None if r.covariance_enu is None else np.asarray(r.covariance_enu, float).reshape(3, 3)[:2, :2]
        was, before = self.filter.initialized, self.retracer.before(self.filter)
        self.filter.fix(r.stamp_ns, float(e), float(n), cov)
        if not was and self.filter.initialized and not self._placed_back:
            self._placed_back = True
            self._passed_before_fix()
        self._place_retraced(before)

    def _place_retraced(self, before: tuple[float, float, bool] | None) -> None:
        """After a GPS update: the crossings found by re-tracing the track after a large correction
        (`retrace.Retracer`) wait for their ABA like fired ones, placed from the smoothed state at
        their nose tip; never fed back (the landmark would be carried over the re-traced arc)."""
        f = self.filter
        for r in self.retracer.after(f, before, self.trigger, self._trigger_m):
            self.stats.retraced += 1
            back = r.stamp_ns < self._turn_ns          # on the run that ended at the latest reversal
            self._pending.append(Pending(r.trig, r.motion_sign, r.stamp_ns, r.position_en, r.P, r.odometer_m,
                                          f.distance_scale, r.clear, at_nose_m=r.odometer_m, retraced=True,
                                          since_ns=self._since_ns(back), until_ns=self._turn_ns if back else None))

    def _passed_before_fix(self) -> None:
        """The first fix initialised the filter: the crossings passed before it (a run starting
        in a tunnel) are placed back along the odometer and reported, flagged `passed_before_fix`
        and `position_uncertain` (their ABA is usually out of the ring: no window, not assessed)."""
        f = self.filter
        heading = f.motion_heading_rad
        travelled = abs(f.odometer_m)                  # the odometer counts from the first reading
        found = self.trigger.passed_behind(
            f.position_en, heading, travelled, self._trigger_m(), f.sigma_along_m(heading + math.pi / 2),
            f.heading_sigma_rad, math.sqrt(max(f.P[SCALE, SCALE], 0.0)) * travelled)
        stamp_ns = f.state_ns if f.state_ns is not None else self._stream_ns
        for trig, behind_m in found:
            self.stats.before_fix += 1
            at_nose_m = f.odometer_m - f.motion_sign * behind_m / f.distance_scale
            self.retracer.fired(stamp_ns, at_nose_m, trig)
            self._pending.append(Pending(trig, f.motion_sign, int(stamp_ns), f.position_en, f.P.copy(),
                                          f.odometer_m, f.distance_scale, False, before_fix=True,
                                          at_nose_m=at_nose_m))

    def _velocity(self, r: VelocityInput) -> list[Passage]:
        stamp_ns, v_east_mps, v_north_mps = r.stamp_ns, r.v_east_mps, r.v_north_mps
        self._stream_ns = max(self._stream_ns, int(stamp_ns))
        f = self.filter
        before = self.retracer.before(f)
        f.velocity(stamp_ns, v_east_mps, v_north_mps)
        self._place_retraced(before)
        last, self._last_vel_ns = self._last_vel_ns, int(stamp_ns)
        # a tacho at stand-still stamps its readings with its last edge: they wait in the queue, and
        # the input of the stand-still is released in a burst, when the tacho moves again (a reading
        # stamped later has been fed) or after `stream_silence_s` (its readings said speed 0, and
        # the GPS agrees): it is not silent then
        speed = math.hypot(v_east_mps, v_north_mps)
        silent = self._tacho_seen_ns is None or (
            self._stream_ns - max(self._tacho_seen_ns, self._tacho_key_ns) > self.config.tacho_timeout_s * 1e9
            and not (self._tacho_still and speed < f.config.min_course_speed_mps))
        if not silent or last is None or stamp_ns <= last:
            return []
        sign = 1
        if f.initialized and speed > 0:
            course = math.atan2(v_east_mps, v_north_mps)
            sign = 1 if math.cos(course - f.heading_rad) >= 0 else -1
        self._gps_odo_m += sign * speed * min((stamp_ns - last) * 1e-9, 1.0)
        return self._odometer_step(stamp_ns, self._gps_odo_m, sign, speed, 'gps')

    def _block(self, block: Block) -> list[Passage]:
        self.ring.push(block)
        if self.ring.channels != self._lk_channels:    # the rearmost vertical channel behind the antenna
            self._lk_channels = self.ring.channels
            vertical = [c for c in self._lk_channels if c.axis == 'vertical']
            for row, sign in ((tk.L_BEHIND_FORWARD, 1), (tk.L_BEHIND_BACK, -1)):
                pos = wheel_positions_m(vertical, sign)
                self._lk[row] = -min(pos.values()) if pos else 0.0
        f = self.filter
        if len(f.history) and f.source == 'tacho':
            # stand-still: no tacho edge since the latest, so the blocks after it (less a stretch at
            # either end) hold no travel and need not use up the ring
            keep_ns = int(self.config.standstill_keep_s * 1e9)
            end = self.ring.end_ns
            if end is not None and end - f.history.latest[0] > 2 * keep_ns:
                self.ring.drop_between(f.history.latest[0] + keep_ns, end - keep_ns)
        if not self._pending or not len(f.history):
            return []
        return self._emit_ready(self.filter.history.latest[0])

    # ---- status -------------------------------------------------------------------------------
    def status(self) -> dict[str, Any]:
        """The counters and the filter's state (`localizer_state.status`)."""
        return status(self)

    # ---- internals ----------------------------------------------------------------------------
    def _trigger_m(self, sigma_along_m: float | None = None) -> float:
        """Antenna distance past a nose tip when the last wheel has run window + search margin, for
        the position sigma `sigma_along_m` along the running direction (None: the filter's now)."""
        f = self.filter
        if sigma_along_m is None:
            sigma_along_m = f.sigma_along_m(f.motion_heading_rad)
        return tk.trigger_distance_m(self._lk, sigma_along_m, f.motion_sign)

    def _emit_ready(self, now_ns: int) -> list[Passage]:
        out: list[Passage] = []
        end = self.ring.end_ns
        wait_ns = int(self.config.wait_for_aba_s * 1e9)
        for pend in list(self._pending):
            covered = end is not None and end >= pend.trigger_ns
            if covered or now_ns - pend.trigger_ns > wait_ns:
                self._pending.remove(pend)
                out.extend(self._extract(pend))
        return out

    def _extract(self, pend: Pending) -> list[Passage]:
        cfg, f = self.config, self.filter
        crossing = self.geometry.crossings[pend.trig.index]
        direction = pend.trig.direction
        if not self.ring.channels:
            self.stats.without_aba += 1
            return []
        channels = nose_channels(self.ring.channels, crossing.nose_side, direction, pend.motion_sign)
        if not channels:                      # no instrumented wheel runs over this nose
            self.stats.no_nose_channel += 1
            return []
        fs = self.ring.sample_rate_hz
        heading = self.geometry.heading_rad[pend.trig.index] + (0.0 if direction == 'facing' else math.pi)
        x_now = self.geometry.along_of(pend.trig.index, pend.position_en, direction)
        sigma = math.hypot(f.sigma_along_m(heading, pend.P), math.sqrt(max(pend.P[SCALE, SCALE], 0.0)) * abs(x_now))
        hw = tk.search_half_width_m(self._lk, sigma)
        k, c, d_now = pend.distance_scale, pend.motion_sign, pend.odometer_m
        expected = cfg.impact_offset_facing_m if direction == 'facing' else cfg.impact_offset_trailing_m
        positions = wheel_positions_m([ch for ch, _ in channels], c)

        def x_antenna(stamps_ns: np.ndarray) -> np.ndarray:
            return x_now + c * k * (f.history.distance_at(stamps_ns) - d_now)

        # only the samples that can fall into a window (the whole ring cut into the same windows)
        ring = self.ring
        lo_m, hi_m = -cfg.window_before_m - hw, cfg.window_after_m + hw
        i0, i1 = ring.span_where(x_antenna, lo_m - max(positions.values()), hi_m - min(positions.values()),
                                 f.history.arrays()[0])
        index = np.arange(i0, i1, dtype=np.int64)
        if ring.cuts_in(i0, i1):
            index = index[ring.held(index)]
        stamps = ring.stamp_of(index)
        if stamps.size and (stamps[0] < pend.since_ns or pend.until_ns is not None):
            # only this pass: after the reversal before it (the same rails are run again after it)
            keep = (stamps >= pend.since_ns) & (stamps <= (pend.until_ns if pend.until_ns is not None else stamps[-1]))
            index, stamps = index[keep], stamps[keep]
        x_ant = x_antenna(stamps)
        last_ns = int(ring.stamp_of(np.array([ring.end_index - 1]))[0]) if ring.end_index > ring.start_index else 0
        ends = (ring.start_index, ring.end_index, last_ns)
        out, shifts = [], []
        for ch, wheel in channels:
            x = x_ant + positions[ch.name]
            p, found = self._window(crossing, direction, ch, wheel, index, stamps, x, expected, hw, sigma, fs, k,
                                     pend, ends)
            self.stats.passages += 1
            self.stats.incomplete += not p.complete
            out.append(p)
            self.last_passage = p
            if found:
                shifts.append(p.alignment_shift_m)
        agree = bool(shifts) and max(shifts) - min(shifts) <= cfg.feedback_agreement_m
        if cfg.impact_feedback and pend.trusted and not pend.retraced and agree:
            # the antenna was x_now + shift past the nose tip at the snapshot: a surveyed landmark,
            # carried to the current state along the odometer
            along = x_now + float(np.mean(shifts)) + c * k * (f.odometer_m - d_now)
            if f.along_track(heading, along, cfg.impact_feedback_sigma_m, self.geometry.en[pend.trig.index]):
                self.stats.feedback += 1
        return out

    def _settle(self, channel_name: str, sample_index: int, fs: float, index: np.ndarray, prior: ImpactPrior,
                max_steps: int = 4) -> int:
        """Move an impact estimate to the fixed point of `locate_impact` (same `prior`, its distances at
        `index`) on a window centred on it (+-50 ms, search +-25 ms): the result then depends on the
        signal around the impact only, so live and replayed runs agree."""
        half = int(0.05 * fs)
        if self.ring.cuts_in(sample_index - 2 * half, sample_index + 2 * half):
            return sample_index           # next to a stand-still cut: the samples are not contiguous
        for _ in range(max_steps):
            cut = self.ring.cut(channel_name, sample_index - half, sample_index + half)
            here = prior.over(index, np.arange(sample_index - half, sample_index + half))
            try:
                j = self._locate_impact(cut.data, fs, search=(half // 2, half + half // 2), prior=here)[0]
            except ValueError:
                return sample_index
            moved = sample_index - half + j
            if moved == sample_index:
                break
            sample_index = moved
        return sample_index

    def _window(self, crossing, direction, ch, wheel, index, stamps, x, expected, hw, sigma,
                fs, k, pend: Pending, ends: tuple[int, int, int]) -> tuple[Passage, bool]:
        """One channel's window; also whether its impact was found clearly (for the feedback).
        `index`, `stamps`, `x`: the samples that can fall into it; `ends`: the ring's first and
        end sample index and its last sample's stamp."""
        cfg, f = self.config, self.filter
        flags: list[str] = []
        lo_m, hi_m = -cfg.window_before_m - hw, cfg.window_after_m + hw
        ext = np.flatnonzero((x >= lo_m) & (x <= hi_m))
        shift, impact, rival = 0.0, None, False
        if ext.size:
            a, b = int(ext[0]), int(ext[-1]) + 1
            cut = self.ring.cut(ch.name, int(index[a]), int(index[b - 1]) + 1)
            xs = x[a:b]
            search = np.flatnonzero((xs >= expected - hw) & (xs <= expected + hw))
            if search.size >= 2:
                s_lo, s_hi = int(search[0]), int(search[-1]) + 1
                try:
                    band1 = self._sawp_band1(cut.data, fs)
                    median = float(np.median(band1))
                    prior = ImpactPrior(xs, expected, math.hypot(sigma, cfg.impact_feedback_sigma_m),  # + its spread
                                        cfg.min_impact_contrast * median)
                    j, rival = self._locate_impact(cut.data, fs, search=(s_lo, s_hi), band1=band1, prior=prior)
                except ValueError:          # window too short for the CWT
                    j, band1 = None, None
                if j is not None:
                    edge = max(1, int(0.01 * (s_hi - s_lo)))
                    crest = self._sawp_crest(band1, j, fs)      # the impact's response, found in the search range
                    contrast = float(band1[crest]) / median if median > 0 else math.inf
                    if crest < s_lo + edge or crest >= s_hi - edge or contrast < cfg.min_impact_contrast:
                        flags.append('impact_not_found')
                    else:
                        j = int(np.clip(self._settle(ch.name, int(index[a]) + j, fs, index[a:b], prior)
                                        - int(index[a]), 0, b - a - 1))
                    if rival:               # another crest as likely: the window may sit on either
                        flags.append('position_uncertain')
                    shift = float(expected - xs[j])
                    impact = a + j
                else:
                    flags.append('impact_not_found')
        corrected = x + shift
        win = np.flatnonzero((corrected >= -cfg.window_before_m) & (corrected <= cfg.window_after_m))
        if win.size == 0 or impact is None:
            a = b = 0
            data = np.zeros(0, np.float32)
            dist = np.zeros(0, np.float32)
            first, _, stamp = ends
            if pend.at_nose_m is not None:                # none of it buffered: when the wheel passed the impact
                wheel_m = ch.offset_from_gps_m * pend.motion_sign
                first, stamp = 0, f.history.time_at(pend.at_nose_m + pend.motion_sign * (expected - wheel_m) / k)
            flags.append('truncated')
            impact_index = 0
            speed = abs(k * f.history.rate_mps())
        else:
            a, b = int(win[0]), int(win[-1]) + 1
            cut = self.ring.cut(ch.name, int(index[a]), int(index[b - 1]) + 1)
            data, dist = cut.data, corrected[a:b].astype(np.float32)
            if index[a] == ends[0] or index[b - 1] + 1 == ends[1]:     # the window runs into the ring's ends
                flags.append('truncated')
            if dist[0] > 0.05 - cfg.window_before_m or dist[-1] < cfg.window_after_m - 0.05:
                flags.append('truncated')              # the wheels never ran all of it (a reversal)
            if cut.missing:
                flags.append('missing_samples')
            if cut.clipped:
                flags.append('clipped')
            impact_index = int(np.clip(impact - a, 0, b - a - 1))
            if not a <= impact < b:
                flags.append('truncated')
            stamp = int(stamps[impact])
            first = int(index[a])
            if self.ring.cuts_in(first, int(index[b - 1]) + 1):
                flags.append('standstill_cut')        # the window's time span is mostly the stop:
                speed = abs(k * f.history.rate_mps(stamp))   # the speed at the impact instead
            else:
                span_s = (stamps[b - 1] - stamps[a]) * 1e-9
                d0, d1 = f.history.distance_at(np.array([stamps[a], stamps[b - 1]]))
                speed = abs(k * (d1 - d0) / span_s) if span_s > 0 else 0.0
        if sigma > cfg.position_sigma_limit_m or not pend.trusted:
            flags.append('position_uncertain')
        if pend.before_fix:
            flags.append('passed_before_fix')
        info = [fl for fl in INFO_FLAGS if fl in flags]
        flags = [fl for fl in FLAGS if fl in flags]
        found = impact is not None and not rival and 'impact_not_found' not in flags and 'missing_samples' not in flags
        where_expected = found and abs(shift) <= max(3.0 * sigma, cfg.min_search_m)
        return Passage(
            crossing_id=crossing.id, crossing_type=crossing.type, direction=direction, wheel=wheel,
            channel_name=ch.name, speed_mps=float(speed), sample_rate_hz=float(fs), aba=data,
            distance_m=dist, impact_index=impact_index, stamp_ns=stamp, first_sample_index=first,
            run_id=cfg.run_id, track=crossing.track, axle=ch.axle, side=ch.side,
            latitude_deg=crossing.lat_deg, longitude_deg=crossing.lon_deg,
            impact_distance_m=float(expected), position_sigma_m=float(sigma),
            alignment_shift_m=shift, impact_where_expected=bool(where_expected), complete=not flags,
            flags=flags + info), found
