"""``railtwin demo``: the main job of the README on the bundled set-up.

Today it runs the smallest real end-to-end path: a block stream published by one ROS 2
process (the SYNTHETIC test source) and accounted for, sample by sample, by another
(the topic monitor), both started from the colcon install tree in an isolated domain.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

from railtwin.cli.common import add_json_flag, print_json, print_table
from railtwin.errors import RailtwinError
from railtwin.launch import NodeSpec, ros_env, start, stop

ORDER = 1
SAMPLE_RATE = 2000.0


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the subcommand."""
    p = sub.add_parser('demo', help='run the end-to-end demo over ROS 2 (needs the colcon install tree)')
    p.add_argument('--duration', type=float, default=10.0, help='seconds of signal to stream (default 10)')
    p.add_argument('--rate', type=float, default=5.0, help='multiple of real time (default 5)')
    p.add_argument('--domain-id', type=int, default=42, help='ROS_DOMAIN_ID of the demo (default 42)')
    add_json_flag(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Stream, receive, and report what arrived."""
    if not args.duration > 0 or not args.rate > 0:
        msg = f'--duration {args.duration} and --rate {args.rate} must both be > 0'
        raise RailtwinError(msg)
    env = ros_env(args.domain_id)
    samples = round(args.duration * SAMPLE_RATE)
    monitor = start(
        NodeSpec(
            'railtwin_ros',
            'topic_monitor',
            params={'source': 'sim', 'expect_samples': samples, 'quiet': True},
        ),
        env,
        stderr=subprocess.DEVNULL,
    )
    source = start(
        NodeSpec('railtwin_ros', 'synthetic_source', params={'duration': args.duration, 'rate': args.rate}),
        env,
    )
    try:
        out_source, _ = source.communicate(timeout=args.duration / args.rate + 30)
        out_monitor, _ = monitor.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        msg = 'demo nodes did not finish in time'
        raise RailtwinError(msg) from None
    finally:
        stop(source)
        stop(monitor)
    if source.returncode or monitor.returncode:
        sys.stderr.write(out_source.decode(errors='replace'))
        msg = f'a demo node failed (source exit {source.returncode}, monitor exit {monitor.returncode})'
        raise RailtwinError(msg)
    summary = json.loads(out_monitor.decode())
    if args.json:
        print_json(summary)
        return 0
    print(f'SYNTHETIC sine stream, {args.duration:g} s at {args.rate:g}x real time, domain {args.domain_id}')
    rows: list[list[object]] = [
        [topic, c['blocks'], c['samples'], c['lost_samples'], c['stamp_errors']]
        for topic, c in summary['topics'].items()
    ]
    print_table(['topic', 'blocks', 'samples', 'lost', 'stamp errors'], rows)
    ok = summary['lost_samples'] == 0 and summary['stamp_errors'] == 0 and not summary['silent_topics']
    print(
        'every sample arrived, in order, correctly stamped' if ok else 'LOSS OR STAMP ERRORS: see the table'
    )
    return 0 if ok else 1
