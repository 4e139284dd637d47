"""The eye host process (``python -m eye --pair left|right``).

Foundation stage: the shared host lifecycle only. Stereo terrain, colour
traversability and projection come with the eye issue.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence

from lagr.host import Host
from lagr.keys import PAIRS


class Eye(Host):
    """One LAGR eye computer, serving one stereo pair."""

    name = "eye"

    @classmethod
    def add_arguments(cls, parser: argparse.ArgumentParser) -> None:
        parser.add_argument("--pair", choices=PAIRS, required=True, help="which stereo pair this eye serves")

    @classmethod
    def host_name(cls, args: argparse.Namespace) -> str:
        return f"eye/{args.pair}"


def main(argv: Sequence[str] | None = None) -> int:
    return Eye.main(argv)
