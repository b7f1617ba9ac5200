"""ROS 2 MCAP bags written and read without rclpy (docs/design.md "Recording and replay").

File layout (a rosbag2 directory, what `ros2 bag record -s mcap` produces)::

    <bag>/                      the bag; its name names the run
      <bag>_0.mcap              one self-contained MCAP file per split (Foxglove opens each)
      <bag>_1.mcap ...
      metadata.yaml             rosbag2 v9 metadata, written when the recording is closed

A single ``.mcap`` file (no split, no metadata.yaml) is written when the path ends in ``.mcap``.
Every MCAP file has profile ``ros2``, one ``ros2msg`` schema per type holding the full message
definition with its dependencies, ``cdr`` channels carrying ``offered_qos_profiles`` and
``topic_type_hash`` like rosbag2, zstd- or lz4-compressed chunks, and a metadata record
``aba_run`` naming the run (coach, run id, date, software version, parameters). The ABA blocks
of a span have chunks of their own after the span's other messages, each followed by an index
record of their headers (`block_index`), so a reader gets the headers without decompressing.

Crash safety: a chunk is written to the file with one unbuffered write as soon as it is full or
older than ``flush_interval_s``, so a process killed with SIGKILL loses at most the chunk in
progress. `read_messages` reads such a file (no summary, no footer, a record cut anywhere) up to
its last complete chunk and warns with `TruncatedBagWarning`; `repair` rewrites it into a
complete file and metadata.yaml so other tools (rosbags, ros2 bag) open it as well.

Message types: the rosbags Jazzy typestore plus the suite's own ``aba_msgs`` types, registered
from the installed ``.msg`` files (ament index) or from the source tree.

Modules: `types` (names, message types, CDR), `metadata` (run metadata, metadata.yaml),
`writer` (`BagWriter`), `background` (`BackgroundWriter`), `block_index` (the ABA chunks' index
records), `summary` (summary and metadata records read with struct), `reader` (records chunk by
chunk, chunk-level recovery), `messages` (`read_messages`: log-time order, upgrades), `schema`
(messages of an older definition upgraded to the installed one), `info` (`bag_info`, `repair`),
`cli` (``python -m aba_acquisition.bag``).
"""
from .background import BackgroundWriter, free_disk_bytes, low_disk_error
from .cli import main
from .info import BagInfo, TopicInfo, bag_info, repair
from .metadata import read_metadata_yaml, run_metadata, software_version, write_metadata_yaml
from .messages import read_messages
from .reader import FileDamage, bag_files
from .schema import BagSchemaError, SchemaUpgrade, TopicSchemaError
from .types import (COMPRESSIONS, MCAP_MAGIC, REPAIR_METADATA_NAME, ROSBAG2_VERSION, RUN_METADATA_NAME,
                    SUITE_TOPICS, BagDamageWarning, BagMessage, BagSchemaWarning, BagSource, CorruptBagWarning,
                    MissingBagFileWarning,
                    PathLike, TruncatedBagWarning, aba_msgs_dir, decode, encode, message_class, message_definition,
                    normalize_msgtype, normalize_topic, offered_qos, qos_profile_dict, type_hash, typestore)
from .writer import BagWriter

__all__ = [
    'BackgroundWriter', 'free_disk_bytes', 'low_disk_error', 'main', 'BagInfo', 'TopicInfo', 'bag_info', 'repair',
    'read_metadata_yaml', 'run_metadata', 'software_version', 'write_metadata_yaml', 'FileDamage', 'bag_files',
    'read_messages', 'BagSchemaError', 'SchemaUpgrade', 'TopicSchemaError', 'BagSchemaWarning', 'COMPRESSIONS',
    'MCAP_MAGIC', 'REPAIR_METADATA_NAME', 'ROSBAG2_VERSION', 'RUN_METADATA_NAME',
    'SUITE_TOPICS', 'BagDamageWarning', 'BagMessage', 'BagSource', 'CorruptBagWarning', 'MissingBagFileWarning',
    'PathLike', 'TruncatedBagWarning', 'aba_msgs_dir', 'decode', 'encode', 'message_class', 'message_definition',
    'normalize_msgtype', 'normalize_topic', 'offered_qos', 'qos_profile_dict', 'type_hash', 'typestore', 'BagWriter',
]
