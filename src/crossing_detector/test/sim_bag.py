"""A `localizer_sim.SimulatedRun` written to an MCAP bag as the acquisition nodes publish it."""
from aba_acquisition.bag import BagWriter
from crossing_detector.localizer_input import TOPICS
from crossing_detector.localizer_sim import T0_NS, to_message


def write_run_bag(sc, path, compression: str = 'zstd', kinds=('aba', 'tacho', 'fix', 'vel')):
    """Every event of `sc` of the given input kinds, logged at its stamp (not before the run start)."""
    with BagWriter(path, compression=compression) as w:
        for ev in sc.events():
            kind, msg = to_message(ev)
            if kind in kinds:
                stamp = ev[1].stamp_ns if kind == 'aba' else ev[1]
                w.write(*TOPICS[kind], msg, log_time_ns=max(int(stamp), T0_NS))
    return path
