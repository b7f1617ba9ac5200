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
from typing import Any, Iterator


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

    def push(self, key_ns: int, rank: int, item: Any) -> Iterator[tuple[int, Any]]:
        """Queue one input; yields the (rank, item) pairs that may be processed now, in order."""
        heapq.heappush(self._heap, (key_ns, rank, next(self._arrivals), item))
        keys = self._stream_key_ns
        old = keys[rank]
        if old is None or key_ns > old:
            keys[rank] = key_ns
        if self._first_key_ns is None:
            self._first_key_ns = key_ns
        if self._newest_ns is None or key_ns > self._newest_ns:
            self._newest_ns = key_ns
        silent_before = self._newest_ns - self.silence_ns
        watermark = None
        for k in keys:
            k = self._first_key_ns if k is None else k
            if k >= silent_before and (watermark is None or k < watermark):
                watermark = k
        assert watermark is not None      # the newest stream is never silent
        return self.release(max(watermark - 1, silent_before))

    def release(self, up_to_ns: int | None) -> Iterator[tuple[int, Any]]:
        """Yield the queued inputs with keys up to `up_to_ns` (all of them for None)."""
        heap = self._heap
        while heap and (up_to_ns is None or heap[0][0] <= up_to_ns or len(heap) > self.max_queued):
            _, rank, _, item = heapq.heappop(heap)
            yield rank, item
