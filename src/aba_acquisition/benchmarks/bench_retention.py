#!/usr/bin/env python3
"""Disk retention cost: how long deleting the raw data of one finished run takes (the run is
rewritten as a bag of its passages and assessments, `aba_acquisition.retention`), for runs of
8 x 25.6 kHz noise-like ABA (zstd) with one passage and one assessment per `--passage-every-s`.

    source tools/env.sh
    python src/aba_acquisition/benchmarks/bench_retention.py [--duration-s 160] [--runs 2]
"""
from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
from rclpy.serialization import serialize_message

from aba_acquisition import bag, topics
from aba_acquisition.channels import Block
from aba_acquisition.msg_conv import block_to_msg
from aba_acquisition.retention import Retention
from bench_bag import BLOCK, BLOCK_NS, CHANNELS, N_CH, RATE_HZ   # the recording benchmark's stream


def write_run(path: Path, duration_s: float, passage_every_s: float, seed: int) -> int:
    """A finished aba-record run; returns its number of passages."""
    from aba_msgs.msg import CrossingAssessment, CrossingPassage
    rng = np.random.default_rng(seed)
    t0_ns = time.time_ns()
    block_ns = BLOCK_NS
    n_blocks = int(duration_s * RATE_HZ / BLOCK)
    every = max(1, int(passage_every_s * 1e9 / block_ns))
    passages = 0
    with bag.BagWriter(path, bag.run_metadata(run_id=path.name, recorder='aba-record')) as w:
        for i in range(n_blocks):
            data = rng.normal(0, 30, (N_CH, BLOCK)).astype(np.float32)
            t = t0_ns + i * block_ns
            w.write_cdr(topics.ABA_RAW.bag_name, topics.ABA_RAW.msgtype,
                        serialize_message(block_to_msg(Block(i, i * BLOCK, RATE_HZ, t, CHANNELS, data))), t)
            if i % every == every - 1:
                p = CrossingPassage(run_id=path.name, channel_name=CHANNELS[0].name)
                p.aba = data[0].tolist() * 4          # a 0.2 s window as the localizer cuts it
                w.write_cdr(topics.PASSAGE.bag_name, topics.PASSAGE.msgtype, serialize_message(p), t)
                w.write_cdr(topics.ASSESSMENT.bag_name, topics.ASSESSMENT.msgtype,
                            serialize_message(CrossingAssessment(run_id=path.name)), t)
                passages += 1
    return passages


def size_bytes(path: Path) -> int:
    return sum(f.stat().st_size for f in path.rglob('*') if f.is_file())


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--duration-s', type=float, default=160.0, help='length of each run [s]')
    ap.add_argument('--runs', type=int, default=2)
    ap.add_argument('--passage-every-s', type=float, default=10.0)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix='aba_bench_retention_') as tmp:
        root = Path(tmp)
        for k in range(args.runs):
            write_run(root / f'aba_run{k}', args.duration_s, args.passage_every_s, k)
        before = size_bytes(root)
        r = Retention(root, root / 'aba_current', max_bytes=0, log=lambda _m: None)
        t0 = time.perf_counter()
        done = r.enforce()
        elapsed = time.perf_counter() - t0
        after = size_bytes(root)
    raw_mb = sum(d.freed_bytes for d in done) / 1e6
    print(f'{len(done)} runs of {args.duration_s:g} s (8 x 25.6 kHz, zstd): {before / 1e6:.1f} MB -> '
          f'{after / 1e6:.2f} MB kept ({sum(d.kept_messages for d in done)} passages + assessments)')
    print(f'deleted {raw_mb:.1f} MB of raw data in {elapsed:.2f} s: {elapsed / len(done):.2f} s per run, '
          f'{raw_mb / elapsed:.0f} MB/s (reading the run for its passages dominates)')


if __name__ == '__main__':
    main()
