"""Stamp-ordered release of the localizer's inputs: a k-way merge of time-ordered streams.

Inputs wait in a heap keyed by (key stamp, stream rank, arrival) and leave it once every stream
has delivered a later key (the watermark), so the order in which they are processed does not
depend on how the topics interleave on arrival, however far one topic lags the others (a loaded
executor in fast replay): a bag replayed offline gives the live run's passages. A stream more
than ``silence_ns`` behind the newest key is not waited for (a dead sensor, the GPS velocity in
an outage, a tacho at stand-still whose stamp is its last pulse); a stream not seen yet counts
as silent since the first input, so a topic that starts late is waited for too. The heap is
bounded (``max_queued``): a stream stamped far ahead cannot grow it.
"""
from __future__ import annotations

import heapq
import itertools
from typing import Any


class InputQueue:
    """Inputs of `n_streams` streams (rank 0 first at equal keys), released in key order."""

    def __init__(self, n_streams: int, silence_ns: int, max_queued: int) -> None:
        self.n_streams = n_streams
        self.silence_ns = int(silence_ns)
        self.max_queued = max_queued
        self._heap: list[tuple[int, int, int, Any]] = []
        self._arrivals = itertools.count()
        self._stream_key_ns: list[int | None] = [None] * n_streams   # newest key per stream
        self._newest_ns: int | None = None
        self._first_key_ns: int | None = None

    def __len__(self) -> int:
        return len(self._heap)

    def push(self, key_ns: int, rank: int, item: Any) -> list[tuple[int, Any]]:
        """Queue one input; returns the (rank, item) pairs that may be processed now, in order."""
        heapq.heappush(self._heap, (key_ns, rank, next(self._arrivals), item))
        keys = self._stream_key_ns
        old = keys[rank]
        if old is None or key_ns > old:
            keys[rank] = key_ns
        first = self._first_key_ns
        if first is None:
            self._first_key_ns = first = key_ns
        newest = self._newest_ns
        if newest is None or key_ns > newest:
            self._newest_ns = newest = key_ns
        silent_before = newest - self.silence_ns
        watermark = newest                # the newest stream is never silent
        for k in keys:
            if k is None:
                k = first
            if silent_before <= k < watermark:
                watermark = k
        up_to = watermark - 1 if watermark - 1 > silent_before else silent_before
        if self._heap[0][0] > up_to and len(self._heap) <= self.max_queued:
            return []                     # nothing due (most pushes): no call into `release`
        return self.release(up_to)

    def release(self, up_to_ns: int | None) -> list[tuple[int, Any]]:
        """The queued inputs with keys up to `up_to_ns` (all of them for None), taken off the queue."""
        heap = self._heap
        out: list[tuple[int, Any]] = []
        while heap and (up_to_ns is None or heap[0][0] <= up_to_ns or len(heap) > self.max_queued):
            _, rank, _, item = heapq.heappop(heap)
            out.append((rank, item))
        return out
