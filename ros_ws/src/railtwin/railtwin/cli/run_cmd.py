"""``railtwin run``: start a configured set of ROS 2 nodes under the supervisor."""

from __future__ import annotations

import argparse

from railtwin.supervisor import Supervisor, load_run_config, with_domain

ORDER = 2


def register(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    """Add the subcommand."""
    p = sub.add_parser(
        'run',
        help='start the nodes of a supervisor YAML file; Ctrl-C stops them all',
        description='Start the nodes of a supervisor configuration (the replacement of ros2 launch here): '
        'log lines are prefixed with the node name; Ctrl-C or SIGTERM stops every node; when one node '
        'dies unexpectedly, all are stopped and the exit code is 2.',
    )
    p.add_argument('config', help='supervisor YAML file (see railtwin/supervisor.py for the format)')
    p.add_argument('--domain-id', type=int, default=None, help='ROS_DOMAIN_ID, overriding the file')
    p.add_argument('--timeout', type=float, default=None, help='stop everything after this many seconds')
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run until a node ends the run, a node fails, a signal, or the timeout."""
    config = with_domain(load_run_config(args.config), args.domain_id)
    reason = Supervisor(config).run(timeout=args.timeout)
    print(f'railtwin run: {reason}')
    return 0
