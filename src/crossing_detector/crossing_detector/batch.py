"""The localizer as a batch step over a recorded bag: the same `Localizer` core and the same
message reads (`localizer_input.handle`) as `localizer_node`, fed in the bag's log-time order,
so a replayed bag gives the passages the live run gave.

    from crossing_detector.batch import localize_bag
    passages = localize_bag('run.mcap', load_register('crossings.csv'), LocalizerConfig())
"""
from __future__ import annotations

from pathlib import Path
from typing import Iterator, Mapping

from aba_acquisition.bag import decode, normalize_topic, read_messages

from .localizer import Localizer, LocalizerConfig
from .localizer_input import TOPICS, handle
from .passage import Passage
from .register import Register


def iter_bag_passages(bag_path: str | Path, register: Register,
                      config: LocalizerConfig = LocalizerConfig(),
                      topics: Mapping[str, str] | None = None, damage: list | None = None) -> Iterator[Passage]:
    """Passages as they are found; `topics` maps input kinds ('aba', 'tacho', 'fix', 'vel') to
    bag topics when they were recorded under other names; what the reader skipped in a damaged
    bag is appended to `damage` (`aba_acquisition.bag.FileDamage`)."""
    names = {kind: normalize_topic((topics or {}).get(kind, default)) for kind, (default, _) in TOPICS.items()}
    kind_of = {topic: kind for kind, topic in names.items()}
    core = Localizer(register, config)
    for m in read_messages(bag_path, topics=list(kind_of), damage=damage):
        yield from handle(core, kind_of[m.topic], decode(m.msgtype, m.cdr))
    yield from core.flush()


def localize_bag(bag_path: str | Path, register: Register, config: LocalizerConfig = LocalizerConfig(),
                 topics: Mapping[str, str] | None = None) -> list[Passage]:
    """Every passage of a bag (see `iter_bag_passages`)."""
    return list(iter_bag_passages(bag_path, register, config, topics))
