"""The simulator host process (``python -m sim_bridge``).

Foundation stage: the process runs the shared host lifecycle (session,
liveliness, status). The vehicle model, cameras, CAN side and clock come
with the simulator issue.
"""

from __future__ import annotations

from collections.abc import Sequence

from lagr.host import Host


class SimBridge(Host):
    """The vehicle and its world, standing in for the LAGR robot."""

    name = "sim"


def main(argv: Sequence[str] | None = None) -> int:
    return SimBridge.main(argv)
