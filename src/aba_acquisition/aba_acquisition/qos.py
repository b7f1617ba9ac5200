"""rclpy QoS profiles of the suite's topics (the plain-data profiles are in `topics`; docs/design.md,
"Data flow and topics"), reliable for raw streams, passages and assessments alike.

Raw-stream *publishers* are reliable so that both best-effort monitors and the subscribers
that must not lose a block (localizer, recorder) can match: a best-effort publisher cannot
serve a reliable subscriber (docs/ros2-from-pypi.md).
"""
import os
import tempfile

from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

from . import topics
from .topics import QosSpec


def profile(spec: QosSpec) -> QoSProfile:
    """The rclpy profile of a `topics.QosSpec`."""
    kwargs = {'depth': spec.depth} if spec.history == 'keep_last' else {}
    return QoSProfile(history=HistoryPolicy[spec.history.upper()],
                      reliability=ReliabilityPolicy[spec.reliability.upper()],
                      durability=DurabilityPolicy[spec.durability.upper()], **kwargs)


def spec_of(qos: QoSProfile) -> QosSpec:
    """The plain-data form of an rclpy profile (for a bag's offered-profile metadata)."""
    return QosSpec(reliability=qos.reliability.name.lower(), history=qos.history.name.lower(),  # type: ignore[arg-type]
                   depth=int(qos.depth), durability=qos.durability.name.lower())  # type: ignore[arg-type]


#: best effort, keep last 5 (the sensor-data profile): for monitors that tolerate loss
SENSOR_QOS = profile(topics.SENSOR)

#: raw 25.6 kHz blocks, GPS, tacho: reliable, a few seconds of 50 ms blocks kept
STREAM_QOS = profile(topics.STREAM)

#: subscriptions that must not lose a stream message (the localizer's tacho, GPS fix/vel and ABA):
#: reliable KEEP_ALL. A keep-last reader acknowledges a sample when it arrives and overwrites it
#: when its callbacks fall more than `depth` behind: a fast replay on a loaded machine lost 2,659
#: of 7,666 tacho readings that way (issue 20). A keep-all reader overwrites nothing; at its
#: resource limit it stops acknowledging, so a pacing writer (the bridge's acknowledgement wait,
#: `aba-play --fast`) waits for it: back-pressure instead of a silent overwrite. The limit is
#: `LOSSLESS_READER_SAMPLES` in the processes that use `use_fastdds_profile` (every node of the
#: suite, through `node_runner.run_node`, and aba-play), else the Fast DDS default of 5,000
#: (measured). A live sensor's keep-last
#: writer is not held up.
LOSSLESS_QOS = profile(topics.LOSSLESS)

#: crossing passages and assessments: reliable, nothing dropped under bursts
EVENT_QOS = profile(topics.EVENT)


def qos_of(topic: topics.Topic) -> QoSProfile:
    """Publisher (and keep-last subscriber) profile of a suite topic."""
    return profile(topic.qos)


def lossless_qos_of(topic: topics.Topic) -> QoSProfile:
    """Profile of a subscriber that must not lose a message of `topic` (localizer, recorder)."""
    return profile(topic.lossless_qos)


#: unread samples a keep-all reader holds before it stops acknowledging (per topic): small, so a
#: fast replay is paced by the slowest consumer within 5 s of ABA blocks (20/s) and 2 s of tacho
#: readings (50/s), less than the localizer's `stream_silence_s` (10 s): the topics reach it
#: nearly in step and its merge never gives up waiting for one (live = replay).
LOSSLESS_READER_SAMPLES = 100

#: Fast DDS profile of the suite's processes: readers keep at most LOSSLESS_READER_SAMPLES unread
#: samples per topic; writers send a heartbeat every 50 ms instead of 3 s, so a reader that was
#: full gets the samples it refused again at once (with 3 s a live sensor's keep-last writer
#: overflowed meanwhile: 452 of 9,400 tacho readings lost in test_localizer_node at 4x), and
#: `wait_for_all_acked` returns as soon as the readers have the data (measured: fast-mode ack
#: waits 7 s -> 0.2 s over a 33 s scenario on a loaded 2-core machine)
FASTDDS_PROFILE = f"""<?xml version="1.0" encoding="UTF-8" ?>
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <data_writer profile_name="aba_writer" is_default_profile="true">
    <times><heartbeatPeriod><sec>0</sec><nanosec>50000000</nanosec></heartbeatPeriod></times>
  </data_writer>
  <data_reader profile_name="aba_reader" is_default_profile="true">
    <topic><resourceLimitsQos><max_samples>{LOSSLESS_READER_SAMPLES}</max_samples>
      <max_samples_per_instance>{LOSSLESS_READER_SAMPLES}</max_samples_per_instance></resourceLimitsQos></topic>
  </data_reader>
</profiles>
"""
_PROFILE_VARS = ('FASTRTPS_DEFAULT_PROFILES_FILE', 'FASTDDS_DEFAULT_PROFILES_FILE')


def use_fastdds_profile() -> None:
    """Point Fast DDS at FASTDDS_PROFILE for this process (call before `rclpy.init`) unless the
    user has a profile file or another RMW. The file has a fixed name per user and fixed
    content, written atomically: concurrent processes share it, nothing is left per run."""
    if any(os.environ.get(v) for v in _PROFILE_VARS) or \
            os.environ.get('RMW_IMPLEMENTATION', 'rmw_fastrtps_cpp') != 'rmw_fastrtps_cpp':
        return
    path = os.path.join(tempfile.gettempdir(), f'aba_fastdds_{os.getuid()}.xml')
    fd, tmp = tempfile.mkstemp(prefix='aba_fastdds_', suffix='.tmp')
    with os.fdopen(fd, 'w') as f:
        f.write(FASTDDS_PROFILE)
    os.replace(tmp, path)
    for v in _PROFILE_VARS:
        os.environ[v] = path
