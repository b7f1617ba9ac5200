"""Bags recorded with an older message definition: decoded with the schema stored in the bag."""
import math

import numpy as np
import pytest
from mcap.writer import Writer
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from aba_acquisition import bag

T0 = 1_700_000_000_000_000_000
PASSAGE, ASSESSMENT = 'aba_msgs/msg/CrossingPassage', 'aba_msgs/msg/CrossingAssessment'


def older(msgtype: str, *dropped: str) -> str:
    """The installed definition of `msgtype` without the lines declaring `dropped` fields in
    its own section (the message as it was before it gained them)."""
    out, own = [], True
    for line in bag.message_definition(msgtype).splitlines():
        if line.startswith('MSG: '):
            own = False
        if own and len(line.split()) >= 2 and line.split()[1] in dropped:
            continue
        out.append(line)
    return '\n'.join(out) + '\n'


OLD_PASSAGE = older(PASSAGE, 'impact_where_expected')
OLD_ASSESSMENT = older(ASSESSMENT, 'position_sigma_m', 'impact_where_expected')


def store_of(msgtype: str, definition: str):
    store = get_typestore(Stores.EMPTY)
    store.register(get_types_from_msg(definition, msgtype))
    return store


def header(store, i: int):
    return store.types['std_msgs/msg/Header'](
        stamp=store.types['builtin_interfaces/msg/Time'](sec=1_700_000_000 + i, nanosec=5), frame_id='')


def old_passage(store, i: int):
    return store.types[PASSAGE](
        header=header(store, i), run_id='run-2025', crossing_id=f'X{i}', crossing_type='54E1-1:9', track='1',
        direction=1, wheel=0, channel_name='a1_left_z', axle=1, side='left', speed_mps=22.5, latitude_deg=52.0,
        longitude_deg=4.3, sample_rate_hz=25600.0, first_sample_index=1000 * i, impact_index=77,
        aba=np.arange(5, dtype=np.float32) + i, distance_m=np.linspace(-1, 2, 5, dtype=np.float32),
        impact_distance_m=-0.25, position_sigma_m=0.4, alignment_shift_m=0.03, complete=False,
        flags=['position_uncertain'])


def old_assessment(store, i: int, **new_fields):
    return store.types[ASSESSMENT](
        header=header(store, i), run_id='run-2025', crossing_id=f'X{i}', crossing_type='54E1-1:9', direction=0,
        wheel=1, channel_name='a1_left_z', speed_mps=21.0, assessed=True, calibration_state=0, gamma=1234.5,
        band1_hz=np.array([230.0, 350.0]), band2_hz=np.array([460.0, 650.0]), impact_index=42,
        sawp_band1_at_impact=1.7, sawp_band2_at_impact=0.8, sawp_band1=np.ones(3, np.float32),
        sawp_band2=np.zeros(3, np.float32), distance_m=np.arange(3, dtype=np.float32), type1_detected=True,
        type1_severity=0.5, type2_detected=False, type2_severity=0.0, type2_indices=np.array([7], np.uint32),
        type2_distances_m=np.array([0.1], np.float32), level=1, message='type 1', software_version='0.9',
        **new_fields)


def write_mcap(path, topics):
    """topics: [(topic, msgtype, schema text, [cdr, ...])] into one ROS 2 MCAP file."""
    with open(path, 'wb') as f:
        w = Writer(f)
        w.start(profile='ros2', library='test')
        for k, (topic, msgtype, schema, messages) in enumerate(topics):
            sid = w.register_schema(msgtype, 'ros2msg', schema.encode())
            cid = w.register_channel(topic, 'cdr', sid)
            for i, cdr in enumerate(messages):
                w.add_message(cid, T0 + 10 * i + k, cdr, T0 + 10 * i + k)
        w.finish()
    return path


@pytest.fixture
def old_bag(tmp_path):
    sp, sa = store_of(PASSAGE, OLD_PASSAGE), store_of(ASSESSMENT, OLD_ASSESSMENT)
    passages = [bytes(sp.serialize_cdr(old_passage(sp, i), PASSAGE)) for i in range(3)]
    assessments = [bytes(sa.serialize_cdr(old_assessment(sa, i), ASSESSMENT)) for i in range(2)]
    return write_mcap(tmp_path / 'old.mcap', [('/crossings/passage', PASSAGE, OLD_PASSAGE, passages),
                                              ('/crossings/assessment', ASSESSMENT, OLD_ASSESSMENT, assessments)])


def test_the_old_bytes_misread_with_the_installed_definition(old_bag):
    """Why the reader must use the stored schema: the installed layout shifts every later field."""
    from mcap.reader import make_reader
    with open(old_bag, 'rb') as f:
        raw = [m.data for _, ch, m in make_reader(f).iter_messages() if ch.topic == '/crossings/assessment']
    try:
        a = bag.decode(ASSESSMENT, raw[0])
        misread = (a.gamma, a.impact_index, a.message) != (1234.5, 42, 'type 1')
    except Exception:
        misread = True
    assert misread


def test_old_passages_and_assessments_read_with_the_new_fields_at_defaults(old_bag):
    msgs = list(bag.read_messages(old_bag))
    passages = [bag.decode(m.msgtype, m.cdr) for m in msgs if m.topic == '/crossings/passage']
    assessments = [bag.decode(m.msgtype, m.cdr) for m in msgs if m.topic == '/crossings/assessment']
    assert [p.crossing_id for p in passages] == ['X0', 'X1', 'X2']
    for i, p in enumerate(passages):
        assert (p.header.stamp.sec, p.speed_mps, p.first_sample_index, p.impact_index) == \
               (1_700_000_000 + i, 22.5, 1000 * i, 77)
        assert p.aba.tolist() == [float(v + i) for v in range(5)] and p.aba.dtype == np.float32
        assert (p.position_sigma_m, p.alignment_shift_m, p.complete, list(p.flags)) == \
               (0.4, 0.03, False, ['position_uncertain'])
        assert p.impact_where_expected is False           # not recorded: not established
    a = assessments[1]
    assert (a.crossing_id, a.speed_mps, a.assessed, a.gamma, a.impact_index, a.type1_detected, a.level,
            a.message, a.software_version) == ('X1', 21.0, True, 1234.5, 42, True, 1, 'type 1', '0.9')
    assert a.band2_hz.tolist() == [460.0, 650.0] and a.type2_indices.tolist() == [7]
    assert math.isnan(a.position_sigma_m) and a.impact_where_expected is False


def test_current_bags_pass_unchanged(tmp_path):
    store = bag.typestore()
    cdr = bag.encode(ASSESSMENT, old_assessment(store, 0, position_sigma_m=0.2, impact_where_expected=True))
    path = write_mcap(tmp_path / 'new.mcap', [('/crossings/assessment', ASSESSMENT,
                                               bag.message_definition(ASSESSMENT), [cdr])])
    (m,) = bag.read_messages(path)
    assert m.cdr == cdr
    assert not bag.SchemaUpgrade(ASSESSMENT, 'ros2msg', bag.message_definition(ASSESSMENT)).needed


def test_an_unusable_schema_skips_its_topic_only(old_bag, tmp_path):
    sp = store_of(PASSAGE, OLD_PASSAGE)
    good = [bytes(sp.serialize_cdr(old_passage(sp, i), PASSAGE)) for i in range(2)]
    changed = OLD_ASSESSMENT.replace('string crossing_id', 'float64 crossing_id', 1)
    path = write_mcap(tmp_path / 'mixed.mcap', [
        ('/crossings/passage', PASSAGE, OLD_PASSAGE, good),
        ('/crossings/assessment', ASSESSMENT, 'this is not a message definition {', [b'\0' * 8] * 3),
        ('/crossings/health', ASSESSMENT, changed, [b'\0' * 8])])
    errors: list = []
    with pytest.warns(bag.BagSchemaWarning) as record:
        msgs = list(bag.read_messages(path, schema_errors=errors))
    assert [m.topic for m in msgs] == ['/crossings/passage'] * 2
    assert [bag.decode(m.msgtype, m.cdr).crossing_id for m in msgs] == ['X0', 'X1']
    by_topic = {e.topic: e for e in errors}
    assert set(by_topic) == {'/crossings/assessment', '/crossings/health'}
    bad = by_topic['/crossings/assessment']
    assert bad.messages == 3 and 'cannot be parsed' in bad.reason and 'aba_msgs/msg/this' in bad.reason
    assert 'crossing_id changed type from float64 to string' in by_topic['/crossings/health'].reason
    assert sorted(str(w.message).split(': topic ')[1].split()[0] for w in record) == \
        ['/crossings/assessment', '/crossings/health']
    assert all('\n' not in str(w.message) for w in record)
