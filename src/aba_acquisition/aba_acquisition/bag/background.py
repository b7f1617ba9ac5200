"""`BackgroundWriter`: a `BagWriter` on its own thread with a bounded queue and a free-space guard."""
from __future__ import annotations

import shutil
import time
from pathlib import Path
from typing import Any, Mapping, Sequence

from .types import message_definition
from .writer import BagWriter


def free_disk_bytes(path: Path) -> int:
    """Free space of the file system `path` is (or will be) on [bytes]."""
    target = Path(path).absolute()
    while not target.is_dir() and target != target.parent:
        target = target.parent
    return shutil.disk_usage(target).free


def low_disk_error(path: Path, min_free_bytes: int) -> str:
    """'' if the file system of `path` has `min_free_bytes` free, else why recording must not go on."""
    free = free_disk_bytes(path)
    if free >= min_free_bytes:
        return ''
    return f'free disk space {free / 1e6:.0f} MB below the limit {min_free_bytes / 1e6:.0f} MB'


class BackgroundWriter:
    """Writes a `BagWriter` on a thread of its own so the caller (an executor) never blocks.

    `submit` only enqueues; a message is dropped (and counted) when the queue holds more than
    `max_queue_bytes`, after a write error, or once free disk space fell below
    `min_free_bytes`: then the bag is closed cleanly (summary, metadata.yaml), or after a write
    error kept as far as it is on disk (`BagWriter` cuts it back to its last complete chunk),
    and the state says why. `written` counts the messages in complete chunks on disk, so at
    the end it is what the files hold; messages lost with a chunk that could not be written are
    counted in `dropped`. Memory is bounded by `max_queue_bytes` whatever the run length.
    """

    STATES = ('recording', 'disk_full', 'error', 'closed')

    def __init__(self, writer: BagWriter, max_queue_bytes: int = 64 << 20, min_free_bytes: int = 500 << 20,
                 disk_check_period_s: float = 1.0) -> None:
        import queue
        import threading
        self.writer = writer
        self.max_queue_bytes = int(max_queue_bytes)
        self.min_free_bytes = int(min_free_bytes)
        self.disk_check_period_s = disk_check_period_s
        self.state = 'recording'
        self.error = ''
        self.written = 0
        self.dropped = 0
        self._accepted = 0      # messages the BagWriter took (in a chunk, maybe not on disk yet)
        self.free_bytes = free_disk_bytes(writer.path)
        self._queued_bytes = 0
        self._lock = threading.Lock()
        self._queue: queue.SimpleQueue = queue.SimpleQueue()
        self._empty = queue.Empty
        self._last_disk_check = 0.0
        self._rate_t0, self._rate_bytes = time.monotonic(), 0
        self._bytes_in = 0
        self._thread = threading.Thread(target=self._run, name='bag-writer', daemon=True)
        self._check_disk()
        self._thread.start()

    def declare(self, topic: str, msgtype: str, qos: Sequence[Mapping] | None = None) -> None:
        """`BagWriter.add_topic` on the writer thread (the writer is not thread-safe)."""
        try:
            message_definition(msgtype)   # an unknown type fails here, in the caller
        except Exception as exc:
            raise ValueError(f'topic {topic}: unknown message type {msgtype} ({exc})') from None
        self._queue.put(('declare', topic, msgtype, qos))

    def submit(self, topic: str, msgtype: str, cdr: bytes, log_time_ns: int) -> bool:
        """Queue one message; False (and counted as dropped) when it cannot be recorded."""
        size = len(cdr)
        with self._lock:
            if self.state != 'recording' or self._queued_bytes + size > self.max_queue_bytes:
                self.dropped += 1
                return False
            self._queued_bytes += size
        self._queue.put(('message', topic, msgtype, cdr, log_time_ns))
        return True

    @property
    def queued_bytes(self) -> int:
        return self._queued_bytes

    def stats(self) -> dict[str, Any]:
        """Counters and the recording rate since the previous call [MB/s of serialized messages]."""
        now = time.monotonic()
        with self._lock:
            rate = (self._bytes_in - self._rate_bytes) / max(now - self._rate_t0, 1e-9) / 1e6
            self._rate_t0, self._rate_bytes = now, self._bytes_in
            return {'state': self.state, 'error': self.error, 'written': self.written, 'dropped': self.dropped,
                    'mb_per_s': rate, 'queued_mb': self._queued_bytes / 1e6,
                    'file_mb': self.writer.bytes_written / 1e6, 'files': len(self.writer.files),
                    'free_disk_mb': self.free_bytes / 1e6}

    def close(self, timeout_s: float = 30.0) -> None:
        """Write what is queued, then close the bag."""
        self._queue.put(None)
        self._thread.join(timeout_s)
        with self._lock:
            if self.state == 'recording':
                self.state = 'closed'

    # -- writer thread
    def _run(self) -> None:
        while True:
            try:
                item = self._queue.get(timeout=0.2)
            except self._empty:
                item = ()
            if item is None:
                break
            if item and item[0] == 'declare':
                if self.state == 'recording':
                    self._guard(lambda: self.writer.add_topic(*item[1:]))
            elif item:
                self._write(item[1:])
            elif self.state == 'recording':
                self._guard(self.writer.maybe_flush)
            self._check_disk()
        self._guard(self.writer.close)

    def _write(self, message: tuple) -> None:
        if self.state == 'recording':
            try:
                self.writer.write_cdr(*message)
            except Exception as exc:   # disk error, bad type: stop, keep what was written
                self._stop('error', f'write failed: {exc}')
            else:
                with self._lock:
                    self._accepted += 1
                    self.written = self.writer.durable_count
                    self._bytes_in += len(message[2])
        with self._lock:
            self._queued_bytes -= len(message[2])
            if self.state != 'recording':
                self.dropped += 1

    def _guard(self, fn) -> None:
        try:
            fn()
        except Exception as exc:
            self._stop('error', f'{getattr(fn, "__name__", "bag operation")} failed: {exc}')
        else:
            self.written = self.writer.durable_count

    def _check_disk(self) -> None:
        now = time.monotonic()
        if now - self._last_disk_check < self.disk_check_period_s or self.state != 'recording':
            return
        self._last_disk_check = now
        self.free_bytes = free_disk_bytes(self.writer.path)
        error = low_disk_error(self.writer.path, self.min_free_bytes)
        if error:
            self._stop('disk_full', f'{error}: recording stopped, bag closed')

    def _stop(self, state: str, error: str) -> None:
        with self._lock:
            if self.state != 'recording':
                return
            self.state, self.error = state, error
        try:
            self.writer.close()
        except Exception as exc:
            self.error += f'; closing the bag failed: {exc}'
        with self._lock:
            if self.writer.failed:      # what the BagWriter kept, and what was lost with the last chunk
                self.error = self.writer.failed
            self.written = self.writer.durable_count
            self.dropped += self._accepted - self.written

