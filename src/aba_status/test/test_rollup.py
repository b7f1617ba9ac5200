"""The coach rollup core: worst level wins, silence is STALE, verdict statuses are not coach health."""
import pytest

from aba_status.rollup import ERROR, OK, STALE, WARN, Rollup, split_name


def test_worst_task_of_every_node_becomes_the_coach_level():
    r = Rollup(stale_timeout_s=5.0)
    r.update('gps_node: fix', OK, 'fix', now_s=0.0)
    r.update('gps_node: serial', WARN, 'reopened', now_s=0.0)
    r.update('aba_record: recording', OK, 'recording', {'file_mb': '3'}, now_s=0.0)
    s = r.evaluate(now_s=1.0)
    assert s.coach.level == WARN
    assert 'gps_node' in s.coach.message and 'reopened' in s.coach.message
    assert {n.name: n.level for n in s.nodes} == {'gps_node': WARN, 'aba_record': OK}
    r.update('aba_record: recording', ERROR, 'disk full', now_s=1.5)
    assert r.evaluate(now_s=2.0).coach.level == ERROR


def test_a_node_row_with_several_tasks_names_every_task_at_its_level():
    """aba_bringup reports one task per supervised node: the row must not show just one of them."""
    r = Rollup()
    for name in ('gps_node', 'localizer_node', 'detector_node'):
        r.update(f'aba_bringup: {name}', OK, 'running', now_s=0.0)
    row = r.evaluate(now_s=0.1).nodes[0]
    assert row.level == OK and row.message == 'all 3 tasks OK'
    assert row.values == {n: 'OK running' for n in ('detector_node', 'gps_node', 'localizer_node')}
    r.update('aba_bringup: gps_node', WARN, 'respawned (pid 7)', now_s=0.2)
    r.update('aba_bringup: detector_node', WARN, 'respawning in 2 s', now_s=0.2)
    row = r.evaluate(now_s=0.3).nodes[0]
    assert row.level == WARN
    assert row.message == '2 of 3 WARN: detector_node: respawning in 2 s; gps_node: respawned (pid 7)'


def test_a_task_not_repeated_goes_stale_and_so_does_the_coach():
    r = Rollup(stale_timeout_s=2.0)
    r.update('tacho_node: pulses', OK, 'ok', now_s=0.0)
    assert r.evaluate(now_s=1.9).coach.level == OK
    s = r.evaluate(now_s=2.5)
    assert s.coach.level == STALE and s.nodes[0].level == STALE
    assert 'no status for 2.5 s' in s.tasks['tacho_node'][0].message


def test_topic_stale_before_first_message_and_after_silence():
    r = Rollup(topic_timeouts_s={'/tacho': 1.0})
    r.update('tacho_node: pulses', OK, 'ok', now_s=0.0)
    assert r.evaluate(now_s=0.1).topics[0].level == STALE       # never seen: not OK
    r.topic_seen('/tacho', 0.2)
    s = r.evaluate(now_s=1.0)
    assert s.topics[0].level == OK and s.coach.level == OK
    s = r.evaluate(now_s=1.3)
    assert s.topics[0].level == STALE and s.coach.level == STALE
    assert 'silent for 1.1 s' in s.topics[0].message and '/tacho' in s.coach.message


def test_expected_node_never_heard_of_is_stale():
    r = Rollup(expected_nodes=['gps_node'])
    r.update('tacho_node: pulses', OK, 'ok', now_s=0.0)
    s = r.evaluate(now_s=0.5)
    assert s.coach.level == STALE and [n.name for n in s.nodes if n.level == STALE] == ['gps_node']


def test_per_passage_verdicts_are_not_coach_health():
    r = Rollup()
    assert not r.update('D6', ERROR, 'type 2 severity 3', now_s=0.0)   # the detector's per-crossing status
    assert r.evaluate(now_s=0.0).coach.level == STALE                  # nothing reported: never OK
    assert split_name('detector_node: detector') == ('detector_node', 'detector')
    assert split_name('D6') is None and split_name('a b: c') is None


def test_nonsense_settings_are_refused():
    with pytest.raises(ValueError, match='stale_timeout_s'):
        Rollup(stale_timeout_s=0.0)
    with pytest.raises(ValueError, match='/tacho'):
        Rollup(topic_timeouts_s={'/tacho': -1.0})
