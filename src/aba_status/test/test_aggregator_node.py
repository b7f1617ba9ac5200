"""aba-aggregator with a real tacho_node over DDS: the coach is OK while the sensor talks, STALE
when it goes silent (process stopped), OK again when it comes back; nonsense parameters exit 2."""
import signal

from diagnostic_msgs.msg import DiagnosticArray

from acq_ros import Collector, assert_nonsense_exits, start_node, stop_node

AGG = '/diagnostics_agg'


def latest(col: Collector) -> dict:
    msgs = col.get(AGG)
    return {s.name: s for s in msgs[-1].status} if msgs else {}


def level(col: Collector, name: str) -> int | None:
    s = latest(col).get(name)
    return None if s is None else s.level[0]


def test_silent_sensor_goes_stale_and_recovers():
    tacho = start_node('tacho_node')
    agg = start_node('aba-aggregator', {'stale_timeout_s': 2.0, 'publish_period_s': 0.5, 'topics': ['tacho'],
                                        'topic_timeouts_s': [0.5], 'expected_nodes': ['tacho_node']})
    col = Collector({AGG: DiagnosticArray})
    try:
        assert col.wait_for(lambda: level(col, '/coach') == 0, 90, agg), \
            {n: (s.level, s.message) for n, s in latest(col).items()}
        assert level(col, '/coach/topics/tacho') == 0 and level(col, '/coach/tacho_node') == 0
        assert any(kv.key == 'total' for kv in latest(col)['/coach/tacho_node/rate'].values)   # task values kept
        tacho.send_signal(signal.SIGSTOP)          # the sensor hangs: no pulses, no diagnostics
        assert col.wait_for(lambda: level(col, '/coach/topics/tacho') == 3, 20, agg)
        assert level(col, '/coach') == 3 and 'silent' in latest(col)['/coach'].message
        assert col.wait_for(lambda: level(col, '/coach/tacho_node') == 3, 20, agg)   # after stale_timeout_s
        tacho.send_signal(signal.SIGCONT)
        assert col.wait_for(lambda: level(col, '/coach') == 0, 30, agg), latest(col)['/coach'].message
    finally:
        tacho.send_signal(signal.SIGCONT)
        col.close()
        stop_node(tacho)
        rc, err = stop_node(agg)
    assert rc == 0, err


def test_nonsense_parameters_exit_non_zero():
    assert_nonsense_exits('aba-aggregator', [
        ({'stale_timeout_s': 0.0}, "'stale_timeout_s'"),
        ({'topics': ['tacho', 'gps/fix'], 'topic_timeouts_s': [1.0]}, "'topic_timeouts_s' has 1 entries"),
        ({'topics': ['tacho'], 'topic_timeouts_s': [-1.0]}, "timeout of topic '/tacho' must be > 0"),
    ])
