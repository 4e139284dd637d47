"""The paper's picture for rviz2: votes, feedback points and hazards as ``visualization_msgs/MarkerArray``.

- *votes*: one arrow per arbiter action in ``base_link``, as long as its summed vote is high (a vetoed action
  is a short red arrow, the chosen one green), replaced every arbiter cycle;
- *feedback*: a red cylinder of the point's radius in ``map`` per intraversable point the feedback part added;
- *hazards*: an orange cube in ``map`` per bumper, motor-current or wheel-slip hazard.

Feedback points and hazards are added once and kept (rviz2 keeps a marker until it is deleted), so each array
carries only what is new.
"""

from __future__ import annotations

import math
from typing import Any

from lagr.wire import messages

MARKER = "visualization_msgs/msg/Marker"
MARKER_ARRAY = "visualization_msgs/msg/MarkerArray"
ARROW, CUBE, CYLINDER = 0, 1, 3
ADD = 0
ARROW_MAX_M = 1.5
ARROW_VETOED_M = 0.2
CHOSEN, VETOED, VOTED = (0.1, 0.85, 0.2), (0.9, 0.1, 0.1), (0.3, 0.5, 0.9)


def _marker(header: Any, ns: str, ident: int, kind: int, rgb: tuple[float, float, float], **pose: float) -> Any:
    marker = messages.default(MARKER, header=header, ns=ns, id=ident, type=kind, action=ADD, frame_locked=False)
    marker.pose.position.x, marker.pose.position.y = pose.get("x", 0.0), pose.get("y", 0.0)
    marker.pose.position.z = pose.get("z", 0.0)
    yaw = pose.get("yaw", 0.0)
    marker.pose.orientation.z, marker.pose.orientation.w = math.sin(yaw / 2), math.cos(yaw / 2)
    marker.color.r, marker.color.g, marker.color.b = rgb
    marker.color.a = 1.0
    return marker


class VoteArrows:
    """One arrow per action of a ``lagr_msgs/Votes``; the markers are made once and updated each cycle (the
    arbiter's 10 Hz made fresh were a fifth of the bridge's CPU)."""

    def __init__(self) -> None:
        self._markers: list[Any] = []

    def __call__(self, votes: Any) -> Any:
        totals = [float(v) for v in votes.total]
        best = max((abs(v) for v in totals), default=0.0) or 1.0
        while len(self._markers) < len(totals):
            marker = _marker(votes.header, "votes", len(self._markers), ARROW, VOTED)
            marker.scale.y = marker.scale.z = 0.04
            self._markers.append(marker)
        del self._markers[len(totals):]
        for i, (marker, angle, total, vetoed) in enumerate(zip(self._markers, votes.angles, totals, votes.vetoed,
                                                                strict=True)):
            marker.header = votes.header
            marker.scale.x = ARROW_VETOED_M if vetoed else max(0.05, ARROW_MAX_M * max(total, 0.0) / best)
            marker.color.r, marker.color.g, marker.color.b = VETOED if vetoed else CHOSEN if i == votes.chosen \
                else VOTED
            marker.pose.orientation.z, marker.pose.orientation.w = math.sin(angle / 2), math.cos(angle / 2)
        return messages.default(MARKER_ARRAY, markers=self._markers)


def feedback_point(point: Any, ident: int) -> Any:
    """A ``lagr_msgs/FeedbackPoint`` as a red cylinder."""
    marker = _marker(point.header, "feedback", ident, CYLINDER, VETOED, x=point.position.x, y=point.position.y,
                     z=0.25)
    diameter = 2 * max(float(point.radius), 0.05)
    marker.scale.x, marker.scale.y, marker.scale.z = diameter, diameter, 0.5
    return messages.default(MARKER_ARRAY, markers=[marker])


def hazard(found: Any, ident: int) -> Any:
    """A ``lagr_msgs/Hazard`` as an orange cube."""
    marker = _marker(found.header, "hazards", ident, CUBE, (1.0, 0.55, 0.0), x=found.position.x,
                     y=found.position.y, z=0.15)
    marker.scale.x = marker.scale.y = marker.scale.z = 0.3
    return messages.default(MARKER_ARRAY, markers=[marker])
