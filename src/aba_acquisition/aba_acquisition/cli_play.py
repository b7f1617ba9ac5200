"""`aba-play`: publishes a recorded bag into its topics again (`ros2 bag play` is not on PyPI).

The recorded CDR bytes are published unchanged, so header stamps are the original ones. Pacing
follows the recorded log times at 1x, at `--rate N`, or `--fast`: as fast as the subscribers
take it (reliable publishers, at most `--fast-window` unacknowledged messages per topic).

    aba-play bags/sample_run                       # 1x, all topics
    aba-play run_0612 --rate 4 --topics aba/raw tacho gps/fix --start-s 30 --end-s 90
    aba-play run_0612 --fast --wait-for-subscribers 1 --loop
"""
from __future__ import annotations

import argparse
import sys
import time
from typing import Callable, Iterable, Iterator

import rclpy
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import QoSProfile

from . import bag
from .qos import profile, use_fastdds_profile
from .topics import QosSpec
from .msg_conv import message_type_class


def paced(messages: Iterable[bag.BagMessage], rate: float | None,
          clock: Callable[[], float] = time.monotonic,
          sleep: Callable[[float], None] = time.sleep) -> Iterator[bag.BagMessage]:
    """Yield each message when its log time, scaled by 1/`rate`, is due; `rate=None`: at once."""
    t0_bag = t0_wall = None
    for message in messages:
        if rate is not None:
            if t0_bag is None:
                t0_bag, t0_wall = message.log_time_ns, clock()
            delay = t0_wall + (message.log_time_ns - t0_bag) / 1e9 / rate - clock()
            if delay > 0:
                sleep(delay)
        yield message


def qos_from_dicts(profiles: list, fast_window: int | None) -> QoSProfile:
    """Publisher QoS: the recorded offered profile (reliable, depth 100 if none); fast mode:
    reliable with a history of `fast_window` so no unacknowledged message is overwritten."""
    p = profiles[0] if profiles else {}
    if fast_window is not None:
        return profile(QosSpec(depth=fast_window))
    best_effort = str(p.get('reliability', '')).lower() == 'best_effort'
    transient = str(p.get('durability', '')).lower() == 'transient_local'
    return profile(QosSpec(reliability='best_effort' if best_effort else 'reliable',
                           depth=max(int(p.get('depth') or 100), 1),
                           durability='transient_local' if transient else 'volatile'))


class Player(Node):
    """Publishers for the played topics, plus the playback loop."""

    def __init__(self, source: bag.BagSource, topics: list[str] | None, fast_window: int | None) -> None:
        super().__init__('aba_play')
        self.source = source
        self.info = bag.bag_info(source)
        wanted = None if topics is None else {bag.normalize_topic(t) for t in topics}
        missing = sorted((wanted or set()) - set(self.info.topics))
        if missing:
            raise ValueError(f'topics not in the bag: {missing}; it has {sorted(self.info.topics)}')
        self.topics = {t: i for t, i in self.info.topics.items() if wanted is None or t in wanted}
        self.fast_window = fast_window
        self.publishers_ = {t: self.create_publisher(message_type_class(i.msgtype), t,
                                                     qos_from_dicts(i.qos, fast_window))
                            for t, i in self.topics.items()}
        self._since_ack = dict.fromkeys(self.publishers_, 0)

    def wait_for_subscribers(self, count: int, timeout_s: float) -> bool:
        """Wait until every played topic has `count` matched subscriptions (False on timeout)."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline and rclpy.ok():
            if all(p.get_subscription_count() >= count for p in self.publishers_.values()):
                return True
            time.sleep(0.05)
        return False

    def publish(self, message: bag.BagMessage) -> None:
        publisher = self.publishers_[message.topic]
        publisher.publish(message.cdr)
        if self.fast_window is not None:   # back-pressure: wait while half the window is unacked
            self._since_ack[message.topic] += 1
            if self._since_ack[message.topic] >= max(self.fast_window // 2, 1):
                publisher.wait_for_all_acked(Duration(seconds=30))
                self._since_ack[message.topic] = 0

    def drain(self, timeout_s: float = 10.0) -> bool:
        """Wait until reliable subscribers acknowledged everything published."""
        return all(p.wait_for_all_acked(Duration(seconds=timeout_s)) for p in self.publishers_.values())


class Progress:
    """Prints the playback position every `period_s` (stderr)."""

    def __init__(self, start_ns: int, end_ns: int, period_s: float, quiet: bool) -> None:
        self.start_ns, self.span_ns = start_ns, max(end_ns - start_ns, 1)
        self.period_s, self.quiet = period_s, quiet
        self.count = 0
        self.latest_ns = start_ns
        self.t0 = self._last = time.monotonic()

    def update(self, message: bag.BagMessage) -> None:
        self.count += 1
        self.latest_ns = max(self.latest_ns, message.log_time_ns)
        if time.monotonic() - self._last >= self.period_s:
            self.report()

    def report(self) -> None:
        now = self._last = time.monotonic()
        if self.quiet:
            return
        bag_s = (self.latest_ns - self.start_ns) / 1e9
        print(f'aba-play: {100 * bag_s / (self.span_ns / 1e9):5.1f} %  {bag_s:.1f} / {self.span_ns / 1e9:.1f} s '
              f'bag time, {self.count} messages, {bag_s / max(now - self.t0, 1e-9):.2f}x real time',
              file=sys.stderr, flush=True)


def parse_args(argv: list[str]) -> argparse.Namespace:
    ap = argparse.ArgumentParser(prog='aba-play', description=__doc__.split('\n')[0])
    ap.add_argument('bag', nargs='+', help='bag directory, .mcap file, or several files of one run')
    speed = ap.add_mutually_exclusive_group()
    speed.add_argument('--rate', type=float, default=1.0, help='playback speed factor (default 1.0)')
    speed.add_argument('--fast', action='store_true', help='as fast as the subscribers take it')
    ap.add_argument('--fast-window', type=int, default=100,
                    help='--fast: unacknowledged messages allowed per topic (default 100)')
    ap.add_argument('--topics', nargs='+', help='topics to play (default: all in the bag)')
    ap.add_argument('--start-s', type=float, default=0.0, help='start this far into the bag [s]')
    ap.add_argument('--end-s', type=float, help='stop this far into the bag [s]')
    ap.add_argument('--loop', action='store_true', help='play again and again until Ctrl-C')
    ap.add_argument('--wait-for-subscribers', type=int, default=0, metavar='N',
                    help='wait until every played topic has N subscribers before playing')
    ap.add_argument('--wait-timeout-s', type=float, default=30.0,
                    help='give up waiting for subscribers after this long (exit 3) [s]')
    ap.add_argument('--progress-s', type=float, default=5.0, help='progress line period [s]')
    ap.add_argument('--quiet', action='store_true', help='no progress lines')
    args = ap.parse_args(argv)
    if args.rate <= 0 or args.fast_window < 1 or args.start_s < 0 or \
            (args.end_s is not None and args.end_s <= args.start_s):
        ap.error('need --rate > 0, --fast-window >= 1, --start-s >= 0 and --end-s > --start-s')
    return args


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    ros_args = argv[argv.index('--ros-args'):] if '--ros-args' in argv else []
    args = parse_args(argv[:len(argv) - len(ros_args)])
    source = args.bag[0] if len(args.bag) == 1 else args.bag
    use_fastdds_profile()
    rclpy.init(args=['aba-play'] + ros_args)
    node = None
    try:
        node = Player(source, args.topics, args.fast_window if args.fast else None)
        info = node.info
        if info.start_ns is None:
            print('aba-play: the bag holds no message', file=sys.stderr)
            return 1
        for path in info.truncated_files:
            print(f'aba-play: WARNING {path} is truncated: played up to its last complete chunk',
                  file=sys.stderr)
        if args.wait_for_subscribers and not node.wait_for_subscribers(args.wait_for_subscribers,
                                                                       args.wait_timeout_s):
            counts = {t: p.get_subscription_count() for t, p in node.publishers_.items()}
            print(f'aba-play: fewer than {args.wait_for_subscribers} subscribers after '
                  f'{args.wait_timeout_s} s: {counts}', file=sys.stderr)
            return 3
        start_ns = info.start_ns + int(args.start_s * 1e9)
        end_ns = None if args.end_s is None else info.start_ns + int(args.end_s * 1e9)
        progress = Progress(start_ns, info.end_ns if end_ns is None else min(end_ns, info.end_ns),
                            args.progress_s, args.quiet)
        while rclpy.ok():
            for message in paced(bag.read_messages(source, list(node.topics), start_ns, end_ns),
                                 None if args.fast else args.rate):
                if not rclpy.ok():
                    break
                node.publish(message)
                progress.update(message)
            if not args.loop:
                break
        progress.report()
        if rclpy.ok() and not node.drain():
            print('aba-play: some subscribers did not acknowledge every message', file=sys.stderr)
    except KeyboardInterrupt:
        pass
    except (ValueError, OSError) as exc:
        print(f'aba-play: {exc}', file=sys.stderr)
        return 2
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
