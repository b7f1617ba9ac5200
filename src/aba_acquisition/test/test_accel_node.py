"""accelerometer_node over real DDS: blocks, stamps, metadata, clipping, sources, bad parameters."""
import os
import time
from pathlib import Path

import numpy as np
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from scipy.io import wavfile

from aba_msgs.msg import AbaBlock
from acq_ros import Collector, assert_nonsense_exits, start_node, stop_node
from aba_acquisition.msg_conv import block_from_msg
from test_accel_sources import install_fake_nidaqmx

CONFIG = Path(__file__).resolve().parents[1] / 'config' / 'accelerometer.yaml'
FS = 25600.0


def statuses(col, task):
    return [st for arr in col.get('/diagnostics') for st in arr.status
            if st.name == f'accelerometer_node: {task}']


def check_contiguous(blocks, n):
    seq = [b.sequence for b in blocks]
    assert seq == list(range(seq[0], seq[0] + len(seq))), 'sequence gap'
    assert [b.first_sample_index for b in blocks] == [s * n for s in seq]


def test_params_file_blocks_contiguous_stamped_by_sample_index():
    col = Collector({'/aba/raw': AbaBlock, '/diagnostics': DiagnosticArray})
    proc = start_node('accelerometer_node', params_file=CONFIG)
    try:
        msgs = col.wait_count('/aba/raw', 30, 30.0, proc)
        received_ns = time.time_ns()
        assert len(msgs) >= 30, proc.poll()
        assert col.wait_for(lambda: statuses(col, 'rate'), 10.0, proc)
    finally:
        rc, err = stop_node(proc)
        col.close()
    assert rc == 0, err
    cfg = yaml.safe_load(CONFIG.read_text())['accelerometer_node']['ros__parameters']
    blocks = [block_from_msg(m) for m in msgs]
    check_contiguous(blocks, cfg['block_samples'])
    start = blocks[0].stamp_ns - round(blocks[0].first_sample_index * 1e9 / FS)
    for b in blocks:      # stamps from the index, not from publish times
        assert b.stamp_ns == start + round(b.first_sample_index * 1e9 / FS)
        assert b.data.shape == (8, 1280) and b.sample_rate_hz == FS
    assert 0 < received_ns - blocks[-1].stamp_ns < 5e9
    ch = blocks[0].channels
    assert [c.name for c in ch] == cfg['channel_names']
    assert [c.axle for c in ch] == cfg['channel_axles'] and [c.side for c in ch] == cfg['channel_sides']
    assert [c.axis for c in ch] == cfg['channel_axes']
    assert [c.offset_from_gps_m for c in ch] == cfg['channel_offsets_from_gps_m']
    assert all(c.unit == 'm/s^2' for c in ch) and msgs[0].header.frame_id == 'aba'
    assert not any(b.clipped.any() for b in blocks)


def test_clipping_flagged_and_reported():
    col = Collector({'/aba/raw': AbaBlock, '/diagnostics': DiagnosticArray})
    params = {'channel_names': ['z1', 'z2'], 'channel_axles': [1, 2], 'channel_sides': ['left', 'left'],
              'channel_axes': ['vertical', 'vertical'], 'channel_offsets_from_gps_m': [1.25, -1.25],
              'channel_ranges_mps2': [5.0, 1000.0], 'block_samples': 640}
    proc = start_node('accelerometer_node', params)
    try:
        msgs = col.wait_count('/aba/raw', 10, 30.0, proc)
        assert col.wait_for(lambda: any(s.level[0] == 1 for s in statuses(col, 'clipping')), 10.0, proc)
    finally:
        rc, err = stop_node(proc)
        col.close()
    assert rc == 0, err
    blocks = [block_from_msg(m) for m in msgs]
    check_contiguous(blocks, 640)
    assert all(b.clipped.tolist() == [True, False] for b in blocks)
    assert all(np.abs(b.data[0]).max() >= 5.0 for b in blocks)
    assert 'z1' in [s for s in statuses(col, 'clipping') if s.level[0] == 1][0].message


def test_file_source_replays_the_file_at_sample_pace(tmp_path):
    data = (np.random.default_rng(0).standard_normal((12800, 2)) * 3).astype(np.float32)   # 0.5 s
    wavfile.write(tmp_path / 'run.wav', int(FS), data)
    col = Collector({'/aba/raw': AbaBlock, '/diagnostics': DiagnosticArray})
    params = {'source': 'file', 'file_path': str(tmp_path / 'run.wav'), 'channel_names': ['l', 'r'],
              'channel_axles': [1, 1], 'channel_sides': ['left', 'right'], 'channel_axes': ['vertical'] * 2,
              'channel_offsets_from_gps_m': [0.0, 0.0], 'channel_ranges_mps2': [500.0, 500.0],
              'wait_for_subscribers': 1}
    t0 = time.monotonic()
    proc = start_node('accelerometer_node', params)
    try:
        msgs = col.wait_count('/aba/raw', 10, 30.0, proc)
        assert col.wait_for(lambda: any('exhausted' in s.message for s in statuses(col, 'source')), 10.0, proc)
    finally:
        rc, err = stop_node(proc)
        col.close()
    assert rc == 0, err
    blocks = [block_from_msg(m) for m in msgs]
    assert len(blocks) == 10 and blocks[0].sequence == 0
    check_contiguous(blocks, 1280)
    np.testing.assert_array_equal(np.hstack([b.data for b in blocks]), data.T)
    # real pace: 10 blocks of 50 ms cannot arrive faster than 0.45 s after the first
    assert (blocks[-1].stamp_ns - blocks[0].stamp_ns) == 450_000_000
    assert time.monotonic() - t0 > 0.45


def lost_samples(status) -> int:
    return int({kv.key: kv.value for kv in status.values}.get('lost_samples', 0))


def test_nidaqmx_source_with_fake_driver_restarts_after_overflow(tmp_path):
    install_fake_nidaqmx(tmp_path)
    env = {'PYTHONPATH': f"{tmp_path}{os.pathsep}{os.environ.get('PYTHONPATH', '')}",
           'FAKE_NIDAQMX_FAIL_READ': '5'}
    params = {'source': 'nidaqmx', 'channel_names': ['z1', 'z2'], 'channel_axles': [1, 1],
              'channel_sides': ['left', 'right'], 'channel_axes': ['vertical'] * 2,
              'channel_offsets_from_gps_m': [0.0, 0.0], 'channel_ranges_mps2': [500.0, 500.0],
              'daq_physical_channels': ['cDAQ1Mod1/ai0', 'cDAQ1Mod1/ai1'],
              'daq_sensitivities_mv_per_g': [10.0, 10.0], 'restart_backoff_s': 0.2, 'wait_for_subscribers': 1}
    col = Collector({'/aba/raw': AbaBlock, '/diagnostics': DiagnosticArray})
    proc = start_node('accelerometer_node', params, env=env)
    try:
        msgs = col.wait_count('/aba/raw', 20, 30.0, proc)
        # the read error is reported at once, the lost samples when data flows again: wait for both
        assert col.wait_for(lambda: any(s.level[0] == 1 and lost_samples(s) > 0 for s in statuses(col, 'drops')),
                            10.0, proc)
    finally:
        rc, err = stop_node(proc)
        col.close()
    assert rc == 0, err
    blocks = [block_from_msg(m) for m in msgs]
    # reads 1-4 fine, read 5 overflows: a visible gap in sequence and sample index, then data again
    assert blocks[0].sequence == 0
    check_contiguous(blocks[:4], 1280)
    gap = blocks[4]
    assert gap.sequence > 4 and gap.first_sample_index == gap.sequence * 1280
    check_contiguous(blocks[4:], 1280)
    for b in blocks[:4]:       # the fake's sine, continuous in the sample index
        idx = b.first_sample_index + np.arange(1280)
        np.testing.assert_allclose(b.data[1], 2 * np.sin(2 * np.pi * 100 * idx / FS), atol=1e-5)
    drops = [s for s in statuses(col, 'drops') if s.level[0] == 1 and lost_samples(s) > 0][-1]
    values = {kv.key: kv.value for kv in drops.values}
    assert int(values['read_errors']) == 1 and int(values['lost_samples']) == gap.first_sample_index - 4 * 1280


NONSENSE = [
    ({'block_samples': 0}, "'block_samples'"),
    ({'source': 'microphone'}, "'source'"),
    ({'sample_rate_hz': 25600}, 'sample_rate_hz'),                  # int for a double parameter
    ({'channel_names': ['a', 'b']}, 'channel_axles has 8 entries but channel_names has 2'),
    ({'channel_sides': ['middle'] * 8}, 'side must be one of'),
    ({'source': 'file'}, "'file_path'"),
    ({'source': 'nidaqmx'}, 'nidaqmx'),
]


def test_nonsense_parameters_exit_non_zero():
    """Each bad parameter set stops the node at start-up with exit code 2 and a clear line."""
    assert_nonsense_exits('accelerometer_node', NONSENSE)
