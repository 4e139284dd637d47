"""The planning host process (``python -m planner_host``).

Foundation stage: the shared host lifecycle only. Mapper, planner, arbiter
and feedback come with the planning-host issue.
"""

from __future__ import annotations

from collections.abc import Sequence

from lagr.host import Host


class PlannerHost(Host):
    """The LAGR planning computer."""

    name = "planner"


def main(argv: Sequence[str] | None = None) -> int:
    return PlannerHost.main(argv)
