"""The supervisor's respawn back-off, give-up and stop on real (ROS-free) processes."""
import time

from aba_bringup.supervisor import NodeSpec, Supervisor


def run_until(sup: Supervisor, done, timeout_s: float = 30.0) -> list:
    events, deadline = [], time.monotonic() + timeout_s
    while time.monotonic() < deadline and not done(events):
        events += sup.step()
        time.sleep(0.01)
    return events


def test_a_node_that_keeps_dying_is_respawned_with_back_off_then_given_up(tmp_path):
    sup = Supervisor([NodeSpec('flaky', 'false', str(tmp_path / 'p.yaml'), respawn=True)],
                     respawn_delay_s=0.05, respawn_max_delay_s=0.1, respawn_max=3)
    sup.start_all()
    events = run_until(sup, lambda ev: any(e.kind == 'gave up' for e in ev))
    assert [e.delay_s for e in events if e.kind == 'respawn scheduled'] == [0.05, 0.1, 0.1]
    assert ([e.kind for e in events].count('respawned') == 3
            and [e.code for e in events if e.kind == 'exited'] == [1] * 4)
    node = sup.nodes['flaky']
    assert node.state == 'failed' and node.restarts == 3 and 'died 4 times in a row' in node.error
    assert [n.spec.name for n in sup.fatal()] == ['flaky']     # required by default


def test_not_required_failure_is_not_fatal_and_stop_ends_the_rest(tmp_path):
    ready = tmp_path / 'ready'
    waits_for_sigint = ['-c', 'import signal, sys, time; signal.signal(2, lambda *a: exit(7)); '
                        f'open({str(ready)!r}, "w").close(); time.sleep(600)']
    sup = Supervisor([NodeSpec('dies', 'false', 'p.yaml'), NodeSpec('lives', 'python3', 'p.yaml',
                                                                     extra_args=waits_for_sigint)], required={'lives'})
    sup.start_all()
    pid = sup.pids()['lives']
    run_until(sup, lambda ev: any(e.kind == 'exited' for e in ev) and ready.exists())
    assert [n.spec.name for n in sup.failed()] == ['dies'] and sup.fatal() == []
    codes = sup.stop(['lives', 'dies'], timeout_s=5.0)
    assert codes == {'dies': 1, 'lives': 7}      # stopped by its SIGINT
    assert sup.pids() == {} and sup.nodes['lives'].state == 'stopped' and pid > 0


def test_finite_node_ending_with_zero_finishes_the_run(tmp_path):
    sup = Supervisor([NodeSpec('bridge', 'true', 'p.yaml', finite=True)])
    sup.start_all()
    events = run_until(sup, lambda ev: any(e.kind == 'finished' for e in ev))
    assert [e.kind for e in events] == ['finished'] and sup.finished() and sup.failed() == []
