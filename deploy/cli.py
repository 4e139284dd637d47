"""The ``lagr`` command: one entry point for the robot's tools.

Each subcommand lives in its own module and is imported only when used, so
``lagr --help`` is quick and a broken optional part never breaks the rest.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

import lagr

# name -> (module with main(argv), one-line help)
SUBCOMMANDS: dict[str, tuple[str, str]] = {
    "router": ("deploy.router", "run the robot's Zenoh router (tcp/127.0.0.1:7447 by default)"),
    "up": ("deploy.up", "run the whole robot for one mission: lagr up --world cul_de_sac"),
    "status": ("deploy.status", "print every running host's status, typed: lagr status --connect ENDPOINT"),
    "certs": ("deploy.security", "make a CA, host certificates and mTLS + access-control Zenoh configs"),
    "record": ("bag.record", "record every message on <ns>/** to MCAP: lagr record -o run.mcap"),
    "replay": ("bag.replay", "publish a recording back onto Zenoh with its timing"),
    "bag": ("bag.cli", "inspect and repair recordings: info, recover, export-can, add-view"),
    "view": ("bag.view", "forward live traffic to the Foxglove app (WebSocket on 127.0.0.1:8765)"),
    "ros2": ("ros2_bridge.host", "the robot as a ROS 2 node on rmw_zenoh's wire (rviz2, ros2 topic, ros2 bag)"),
    "experiment": ("experiments.cli", "the paper's cul-de-sac experiments (paper) and a wider suite (suite)"),
    "bench": ("bench.runner", "run the benchmark suite and print a table of figures"),
    "calibrate": ("eye.calibrate", "a real stereo pair's calibration file from chessboard pictures"),
}


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    parser = argparse.ArgumentParser(
        prog="lagr",
        description="Control-driven mapping and planning (Wooden et al.) as a distributed robot over Zenoh.",
        epilog="Hosts start on their own too: python -m sim_bridge | lowlevel | eye | planner_host --help",
    )
    parser.add_argument("--version", action="version", version=f"lagr {lagr.__version__}")
    parser.add_argument("command", choices=sorted(SUBCOMMANDS), metavar="COMMAND",
                        help="; ".join(f"{name}: {text}" for name, (_, text) in sorted(SUBCOMMANDS.items())))
    parser.add_argument("args", nargs=argparse.REMAINDER, help="arguments of the command (COMMAND --help)")
    if not argv or argv[0] in ("-h", "--help"):
        parser.print_help()
        return 0
    if argv[0] == "--version":
        parser.parse_args(argv[:1])
    parsed = parser.parse_args(argv[:1])
    module = importlib.import_module(SUBCOMMANDS[parsed.command][0])
    return int(module.main(argv[1:]) or 0)


if __name__ == "__main__":
    raise SystemExit(main())
