"""Names, message types and CDR (de)serialization of the suite's bags (rosbags typestore)."""
from __future__ import annotations

import os
from functools import lru_cache
from pathlib import Path
from typing import Any, NamedTuple, Sequence

from mcap.writer import CompressionType

from .. import topics

PathLike = str | os.PathLike
BagSource = PathLike | Sequence[PathLike]

MCAP_MAGIC = b'\x89MCAP0\r\n'
RUN_METADATA_NAME = 'aba_run'
REPAIR_METADATA_NAME = 'aba_repair'    # what `repair` skipped
ROSBAG2_VERSION = 9

#: the recorder's default topics and their types (the table is `aba_acquisition.topics`)
SUITE_TOPICS: dict[str, str] = topics.RECORDED

COMPRESSIONS = {'zstd': CompressionType.ZSTD, 'lz4': CompressionType.LZ4, 'none': CompressionType.NONE}


class BagDamageWarning(UserWarning):
    """A bag file is damaged: its intact part was read, the warning says what was skipped."""


class TruncatedBagWarning(BagDamageWarning):
    """A bag file ends before its footer: read up to the last complete chunk."""


class MissingBagFileWarning(UserWarning):
    """metadata.yaml names a file that is not there: the directory's other .mcap files are read."""


class CorruptBagWarning(BagDamageWarning):
    """A bag file holds damaged chunks (bad CRC, undecodable, lost record framing): skipped."""


class BagSchemaWarning(UserWarning):
    """A topic's stored message definition is unusable: its messages were skipped, the rest read."""


class BagMessage(NamedTuple):
    topic: str          # fully qualified, e.g. "/aba/raw"
    msgtype: str        # e.g. "aba_msgs/msg/AbaBlock"
    log_time_ns: int    # reception time at the recorder [ns since epoch]
    cdr: bytes          # the serialized message, in the installed definition of `msgtype` (a message
                        # of an older definition is upgraded by the reader, `schema.SchemaUpgrade`);
                        # a read-only memoryview into its chunk from `read_messages(views=True)`



def normalize_topic(topic: str) -> str:
    """'aba/raw' -> '/aba/raw' (the recorder stores fully qualified names, like rosbag2)."""
    return topic if topic.startswith('/') else '/' + topic


def normalize_msgtype(msgtype: str) -> str:
    """'aba_msgs/AbaBlock' -> 'aba_msgs/msg/AbaBlock'."""
    parts = msgtype.split('/')
    if len(parts) == 2:
        return f'{parts[0]}/msg/{parts[1]}'
    if len(parts) == 3 and parts[1] == 'msg':
        return msgtype
    raise ValueError(f'not a ROS 2 message type name: {msgtype!r}')


def aba_msgs_dir() -> Path:
    """Where the aba_msgs `.msg` files are: the installed share dir, else the source tree."""
    try:
        from ament_index_python.packages import get_package_share_directory
        installed = Path(get_package_share_directory('aba_msgs')) / 'msg'
        if installed.is_dir():
            return installed
    except Exception:  # no ament index (plain Python): fall back to the source tree
        pass
    source = Path(__file__).resolve().parents[3] / 'aba_msgs' / 'msg'
    if source.is_dir():
        return source
    raise FileNotFoundError('aba_msgs .msg files not found (neither installed nor in the source tree)')


@lru_cache(maxsize=1)
def typestore():
    """The rosbags Jazzy typestore with the aba_msgs types registered (cached)."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore
    store = get_typestore(Stores.ROS2_JAZZY)
    types: dict = {}
    for msg_file in sorted(aba_msgs_dir().glob('*.msg')):
        types.update(get_types_from_msg(msg_file.read_text(), f'aba_msgs/msg/{msg_file.stem}'))
    store.register(types)
    return store


def message_definition(msgtype: str) -> str:
    """Full ros2msg text of `msgtype` with every dependency appended (rosbag2's schema format)."""
    text, _ = typestore().generate_msgdef(normalize_msgtype(msgtype), ros_version=2)
    return text


def type_hash(msgtype: str) -> str:
    """RIHS01 type hash (rosbag2's `topic_type_hash`)."""
    return typestore().hash_rihs01(normalize_msgtype(msgtype))


def decode(msgtype: str, cdr: bytes) -> Any:
    """CDR bytes -> rosbags message object (numeric arrays as numpy arrays)."""
    return typestore().deserialize_cdr(cdr, normalize_msgtype(msgtype))


def encode(msgtype: str, msg: Any) -> bytes:
    """An rclpy message (serialized by rclpy) or a rosbags message object -> CDR bytes."""
    if hasattr(type(msg), 'get_fields_and_field_types') and hasattr(type(msg), '_TYPE_SUPPORT'):
        from rclpy.serialization import serialize_message
        return serialize_message(msg)
    return bytes(typestore().serialize_cdr(msg, normalize_msgtype(msgtype)))


def message_class(msgtype: str):
    """The rosbags dataclass of `msgtype`, for building messages from plain data."""
    return typestore().types[normalize_msgtype(msgtype)]


def offered_qos(spec: topics.QosSpec) -> list[dict]:
    """The offered-profile list of a bag's channel (metadata.yaml) for a `topics.QosSpec`."""
    return [qos_profile_dict(spec.reliability, spec.depth, spec.history, spec.durability)]


def qos_profile_dict(reliability: str = 'reliable', depth: int = 10, history: str = 'keep_last',
                     durability: str = 'volatile') -> dict:
    """One offered QoS profile as rosbag2 v9 writes it in metadata.yaml and MCAP channels."""
    infinite = {'sec': 2147483647, 'nsec': 4294967295}
    return {'history': history, 'depth': int(depth), 'reliability': reliability, 'durability': durability,
            'deadline': dict(infinite), 'lifespan': dict(infinite), 'liveliness': 'automatic',
            'liveliness_lease_duration': dict(infinite), 'avoid_ros_namespace_conventions': False}

