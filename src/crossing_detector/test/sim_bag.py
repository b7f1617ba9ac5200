"""A `localizer_sim.SimulatedRun` written to an MCAP bag as the acquisition nodes publish it."""
from aba_acquisition.bag import BagWriter
from crossing_detector.localizer_input import TOPICS
from crossing_detector.localizer_sim import T0_NS, to_message


def write_run_bag(sc, path, compression: str = 'zstd', kinds=('aba', 'tacho', 'fix', 'vel'), **writer_options):
    """Every event of `sc` of the given input kinds, logged at its stamp (not before the run start);
    `writer_options` go to `BagWriter` (e.g. `split_size_bytes` for a directory bag)."""
    with BagWriter(path, compression=compression, **writer_options) as w:
        for ev in sc.events():
            kind, msg = to_message(ev)
            if kind in kinds:
                stamp = ev[1].stamp_ns if kind == 'aba' else ev[1]
                w.write(*TOPICS[kind], msg, log_time_ns=max(int(stamp), T0_NS))
    return path


def write_old_layout(src, dst):
    """The messages of bag `src` as the recorder wrote them before ABA blocks had chunks of their
    own (one mcap Writer, every topic in the same chunks, in log-time order, no index records)."""
    from aba_acquisition.bag import read_messages
    from aba_acquisition.bag.block_index import BLOCK_INDEX_NAME
    from mcap.reader import make_reader
    from mcap.writer import CompressionType, Writer
    with open(src, 'rb') as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        metadata = [m for m in reader.iter_metadata() if m.name != BLOCK_INDEX_NAME]
    with open(dst, 'wb') as out:
        w = Writer(out, compression=CompressionType.ZSTD)
        w.start(profile='ros2', library='old layout')
        schemas = {s.id: w.register_schema(s.name, s.encoding, s.data) for s in summary.schemas.values()}
        channels = {c.topic: w.register_channel(c.topic, c.message_encoding, schemas[c.schema_id], c.metadata)
                    for c in summary.channels.values()}
        for m in metadata:
            w.add_metadata(m.name, m.metadata)
        for i, m in enumerate(read_messages(src)):
            w.add_message(channels[m.topic], log_time=m.log_time_ns, data=bytes(m.cdr), publish_time=m.log_time_ns,
                          sequence=i)
        w.finish()
    return dst
