"""`crossings/passage` messages of recorded bags as `Passage` objects (no rclpy needed), for the
offline tools (calibration, report)."""
from __future__ import annotations

from typing import Iterator, Sequence

from aba_acquisition import topics
from aba_acquisition.bag import decode, read_messages

from .passage import Passage
from .passage_conv import passage_from_msg


def read_passages(bags: Sequence[str], damage: list | None = None) -> Iterator[Passage]:
    """Every passage of every bag (file or rosbag2 directory), in file order; what a damaged
    bag's reader skipped is appended to `damage` (`aba_acquisition.bag.FileDamage`)."""
    for bag in bags:
        for m in read_messages(bag, topics=[topics.PASSAGE.name], damage=damage):
            yield passage_from_msg(decode(m.msgtype, m.cdr))
