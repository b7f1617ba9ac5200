"""Every node of the suite publishes and subscribes only topics of the one table
(`aba_acquisition.topics`), with its message type and QoS: each node executable runs in its own
process, and the ROS graph (what DDS discovery reports, not the source) is compared with the table."""
from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
import rclpy

from aba_acquisition import topics
from aba_acquisition.qos import spec_of
from aba_acquisition.topics import Topic

ROOT = Path(__file__).resolve().parents[1]
CACHE = os.environ.get('ABA_TEST_PASSAGE_CACHE', '/tmp/aba-crossing-test-passages')
ROS_INTERNAL = {'/rosout', '/parameter_events'}
T = topics

#: node name -> (executable, its parameters, topics published, topics subscribed)
NODES: dict[str, tuple[str, dict, set[Topic], set[Topic]]] = {
    'accelerometer_node': ('accelerometer_node', {}, {T.ABA_RAW, T.DIAGNOSTICS}, set()),
    'gps_node': ('gps_node', {'port': '/nonexistent/ttyGPS'},
                 {T.GPS_FIX, T.GPS_VEL, T.GPS_TIME_REFERENCE, T.DIAGNOSTICS}, set()),
    'tacho_node': ('tacho_node', {}, {T.TACHO, T.DIAGNOSTICS}, set()),
    'localizer_node': ('localizer_node', {'register_path': '{register}'}, {T.PASSAGE, T.DIAGNOSTICS},
                       {T.ABA_RAW, T.TACHO, T.GPS_FIX, T.GPS_VEL}),
    'detector_node': ('detector_node', {'db_path': '{tmp}/health.sqlite'},
                      {T.ASSESSMENT, T.CROSSING_HEALTH, T.DIAGNOSTICS}, {T.PASSAGE}),
    'sim_bridge_node': ('sim_bridge_node', {
        'scenario': str(ROOT / 'src/crossing_sim_bridge/config/scenario_short.yaml'), 'cache_dir': CACHE,
        'wait_for_subscribers': 99, 'wait_timeout_s': 600.0},   # waits: publishes nothing during the test
        {T.ABA_RAW, T.GPS_FIX, T.GPS_VEL, T.TACHO, T.DIAGNOSTICS}, set()),
    'aba_record': ('aba-record', {'output': '{tmp}/run'}, {T.DIAGNOSTICS},
                   {t for t in T.ALL if t.recorded}),
    'aba_aggregator': ('aba-aggregator', {}, {T.DIAGNOSTICS_AGG},
                       {T.DIAGNOSTICS, T.ABA_RAW, T.GPS_FIX, T.TACHO}),
    'aba_status': ('aba-status', {'port': 0}, set(), {T.DIAGNOSTICS_AGG, T.GPS_FIX, T.ASSESSMENT, T.CROSSING_HEALTH}),
}


def _endpoints(node, name: str) -> tuple[set[tuple[str, str]], set[tuple[str, str]]]:
    """(published, subscribed) (topic, type) pairs of node `name`, the ROS-internal topics left out."""
    def pairs(found):
        return {(t, ty) for t, types in found for ty in types if t not in ROS_INTERNAL}
    return (pairs(node.get_publisher_names_and_types_by_node(name, '/')),
            pairs(node.get_subscriber_names_and_types_by_node(name, '/')))


def _qos_ok(spec, allowed) -> bool:
    """Same reliability and durability as one of `allowed` (what discovery reports of an endpoint's
    QoS: history and depth stay local to it)."""
    return any(spec.reliability == a.reliability and spec.durability == a.durability for a in allowed)


@pytest.fixture()
def suite(tmp_path, register):
    procs = []
    for name, (exe, params, _, _) in NODES.items():
        args = [exe, '--ros-args']
        for k, v in params.items():
            v = str(v).format(register=register, tmp=tmp_path)
            args += ['-p', f'{k}:={v}']
        log = open(tmp_path / f'{name}.log', 'w')   # noqa: SIM115 (closed with the process)
        procs.append(subprocess.Popen(args, stdout=log, stderr=subprocess.STDOUT, text=True))
        log.close()
    yield procs
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
    for p in procs:
        try:
            p.wait(30)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


def test_every_node_uses_only_the_topics_of_the_table_with_their_type_and_qos(suite):
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node(f'topic_table_check_{os.getpid()}', context=context)
    try:
        expected = {name: ({(t.bag_name, t.msgtype) for t in pubs}, {(t.bag_name, t.msgtype) for t in subs})
                    for name, (_, _, pubs, subs) in NODES.items()}
        deadline = time.monotonic() + 120
        seen: dict = {}
        while time.monotonic() < deadline:
            names = set(node.get_node_names())
            seen = {n: _endpoints(node, n) for n in NODES if n in names}
            if all(n in seen and exp[0] <= seen[n][0] and exp[1] <= seen[n][1] for n, exp in expected.items()):
                break
            dead = [(p.args[0], p.returncode) for p in suite if p.poll() is not None]
            assert not dead, dead
            time.sleep(0.2)
        assert seen == expected, {n: (seen.get(n), e) for n, e in expected.items() if seen.get(n) != e}
        table = {(t.bag_name, t.msgtype) for t in T.ALL}
        for name, (pubs, subs) in seen.items():
            assert pubs | subs <= table, (name, (pubs | subs) - table)
        # QoS as the table says: publishers its `qos`; subscribers that, the lossless one, or a monitor's
        for t in T.ALL:
            for info in node.get_publishers_info_by_topic(t.bag_name):
                if info.node_name in NODES:
                    assert _qos_ok(spec_of(info.qos_profile), [t.qos]), (info.node_name, t.name, info.qos_profile)
            for info in node.get_subscriptions_info_by_topic(t.bag_name):
                if info.node_name in NODES:
                    assert _qos_ok(spec_of(info.qos_profile), [t.qos, t.lossless_qos, T.SENSOR]), \
                        (info.node_name, t.name, info.qos_profile)
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def test_the_table_is_consistent():
    names = [t.bag_name for t in T.ALL]
    assert len(names) == len(set(names))
    assert all(t.name.startswith('/') == t.name.startswith('/diagnostics') for t in T.ALL)
    assert T.by_name('aba/raw') is T.ABA_RAW and T.by_name('/aba/raw') is T.ABA_RAW and T.by_name('x') is None
    from aba_acquisition import bag
    from aba_acquisition.record_node import PARAMS
    assert bag.SUITE_TOPICS == T.RECORDED
    from aba_acquisition.qos import profile
    for spec in {q for t in T.ALL for q in (t.qos, t.lossless_qos)} | {T.SENSOR}:
        back = spec_of(profile(spec))
        assert back == spec or (spec.history == 'keep_all' and back.history == 'keep_all'), (spec, back)
    assert next(p.default for p in PARAMS if p.name == 'topics') == list(T.RECORDED)


def test_a_bag_declares_the_table_qos_of_a_suite_topic_unless_told_otherwise(tmp_path):
    from aba_acquisition import bag
    from aba_acquisition.msg_conv import message_type_class
    with bag.BagWriter(tmp_path / 'b', qos={T.TACHO.name: bag.offered_qos(T.SENSOR)}) as w:
        for i, (name, msgtype) in enumerate([(t.name, t.msgtype) for t in (T.PASSAGE, T.ABA_RAW, T.TACHO)]
                                            + [('/other', 'std_msgs/msg/String')]):
            w.write(name, msgtype, message_type_class(msgtype)(), 1_000_000_000 + i)
    info = bag.bag_info(tmp_path / 'b')
    assert info.topics[T.PASSAGE.bag_name].qos == bag.offered_qos(T.EVENT)
    assert info.topics[T.ABA_RAW.bag_name].qos == bag.offered_qos(T.STREAM)
    assert info.topics[T.TACHO.bag_name].qos == bag.offered_qos(T.SENSOR)      # what the writer was given
    assert info.topics['/other'].qos == [bag.qos_profile_dict()]
