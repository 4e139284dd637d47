"""The world as ``visualization_msgs/MarkerArray`` for Foxglove (truth only)."""

from __future__ import annotations

import math

from lagr.wire import messages
from sim_bridge.render import OBSTACLE_COLOURS
from sim_bridge.world import Log, Rock, Round, World

CYLINDER, CUBE, SPHERE = 3, 1, 2


def _marker(t: float, ident: int, kind: int, ns: str, x: float, y: float, z: float, sx: float, sy: float, sz: float,
            rgb: tuple[int, int, int], yaw: float = 0.0, pitch: float = 0.0):
    marker = messages.default("visualization_msgs/msg/Marker", header=messages.header(t, "map"), ns=ns, id=ident,
                              type=kind, action=0, frame_locked=False)
    marker.pose.position.x, marker.pose.position.y, marker.pose.position.z = x, y, z
    # yaw about z, then pitch about the new y (for logs lying along their axis)
    cy, sy_, cp, sp = math.cos(yaw / 2), math.sin(yaw / 2), math.cos(pitch / 2), math.sin(pitch / 2)
    marker.pose.orientation.w = cy * cp
    marker.pose.orientation.x = -sy_ * sp
    marker.pose.orientation.y = cy * sp
    marker.pose.orientation.z = sy_ * cp
    marker.scale.x, marker.scale.y, marker.scale.z = sx, sy, sz
    marker.color.r, marker.color.g, marker.color.b = (c / 255 for c in rgb)
    marker.color.a = 1.0
    return marker


def world_markers(world: World, t: float):
    markers = []
    for i, o in enumerate(world.obstacles):
        colour = OBSTACLE_COLOURS[o.kind]
        if isinstance(o, Round):
            markers.append(_marker(t, i, CYLINDER, o.kind, o.x, o.y, o.height / 2, 2 * o.radius, 2 * o.radius,
                                   o.height, colour))
        elif isinstance(o, Log):
            (x0, y0), (x1, y1) = o.start, o.end
            length = math.hypot(x1 - x0, y1 - y0)
            markers.append(_marker(t, i, CYLINDER, "log", (x0 + x1) / 2, (y0 + y1) / 2, o.radius, 2 * o.radius,
                                   2 * o.radius, length, colour, yaw=math.atan2(y1 - y0, x1 - x0), pitch=math.pi / 2))
        elif isinstance(o, Rock):
            xs, ys = [p[0] for p in o.polygon], [p[1] for p in o.polygon]
            markers.append(_marker(t, i, CUBE, "rock", (min(xs) + max(xs)) / 2, (min(ys) + max(ys)) / 2, o.height / 2,
                                   max(xs) - min(xs), max(ys) - min(ys), o.height, colour))
    gx, gy = world.goal
    markers.append(_marker(t, len(markers), SPHERE, "goal", gx, gy, 0.3, 0.6, 0.6, 0.6, (230, 40, 40)))
    return messages.default("visualization_msgs/msg/MarkerArray", markers=markers)
