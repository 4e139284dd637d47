"""The low-level host process (``python -m lowlevel``).

Foundation stage: the shared host lifecycle only. The CAN driver, pose
filter, watchdog, bumper reflex and hazards come with the low-level issue.
"""

from __future__ import annotations

from collections.abc import Sequence

from lagr.host import Host


class LowLevel(Host):
    """The LAGR low-level computer: the only host on the vehicle's CAN bus."""

    name = "lowlevel"


def main(argv: Sequence[str] | None = None) -> int:
    return LowLevel.main(argv)
