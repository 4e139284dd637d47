"""The picture of one run, after the paper's Figs. 8-11.

The planner's saved map (its layers, not just the combined cost) is drawn as
the robot knew the world: stereo obstacles black, colour obstacles brown,
hazards red, feedback points blue, ground seen as free light grey. Over it:
the trajectory the robot drove (from ground truth), the last plan, start and
goal, and — thin and grey, for the reader only — the world's true obstacles.
"""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Circle, Patch, Polygon  # noqa: E402

from lagr.vehicle.vehicle_profile import VehicleProfile, load_vehicle  # noqa: E402
from planner_host.mapper import T_FAR, T_GROUND, T_OBSTACLE, MapperParams  # noqa: E402
from sim_bridge.world import Log, World  # noqa: E402

COLOUR_LETHAL = MapperParams().colour_lethal

LAYER_COLOURS = {
    "unknown": (1.0, 1.0, 1.0),
    "ground": (0.90, 0.90, 0.88),
    "colour": (0.55, 0.36, 0.17),
    "stereo": (0.05, 0.05, 0.05),
    "far": (0.55, 0.55, 0.60),
    "hazard": (0.85, 0.10, 0.10),
    "feedback": (0.15, 0.35, 0.95),
}


def map_image(layers: dict[str, np.ndarray]) -> np.ndarray:
    """RGB image (rows = y up) of the planner's layers: its settled stereo cells, where the map has them."""
    terrain = layers.get("settled", layers["terrain"])
    rgb = np.empty(terrain.shape + (3,), float)
    rgb[...] = LAYER_COLOURS["unknown"]
    rgb[terrain == T_GROUND] = LAYER_COLOURS["ground"]
    colour = layers["colour"]
    rgb[(colour != 255) & (colour >= int(COLOUR_LETHAL * 254))] = LAYER_COLOURS["colour"]
    rgb[terrain == T_FAR] = LAYER_COLOURS["far"]
    rgb[terrain == T_OBSTACLE] = LAYER_COLOURS["stereo"]
    rgb[layers["hazard"]] = LAYER_COLOURS["hazard"]
    rgb[layers["feedback"]] = LAYER_COLOURS["feedback"]
    return rgb


def load_layers(map_file: Path) -> tuple[dict[str, np.ndarray], tuple[float, float, float, float]] | None:
    """The saved map's layers and (resolution, size, origin_x, origin_y), or None."""
    try:
        data = np.load(map_file)
        grid = tuple(float(v) for v in data["grid"])
        layers = {name: data[name] for name in ("terrain", "colour", "hazard", "feedback")}
        if "settled" in data:
            layers["settled"] = data["settled"]
    except (OSError, ValueError, KeyError):
        return None
    return layers, grid  # type: ignore[return-value]


def draw_world_outline(ax, world: World) -> None:
    for ob in world.obstacles:
        if isinstance(ob, Log):
            ax.plot([ob.start[0], ob.end[0]], [ob.start[1], ob.end[1]], color="0.6", lw=1.0, alpha=0.8, zorder=2)
        elif hasattr(ob, "radius"):
            ax.add_patch(Circle((ob.x, ob.y), ob.radius, fill=False, ec="0.6", lw=0.8, alpha=0.8, zorder=2))
        elif hasattr(ob, "polygon"):
            poly = np.array(ob.polygon + (ob.polygon[0],))
            ax.plot(poly[:, 0], poly[:, 1], color="0.6", lw=0.8, alpha=0.8, zorder=2)


def mission_figure(path: Path, world: World, trajectory: np.ndarray, plan: list[tuple[float, float]],
                   map_file: Path | None, summary: dict, title: str | None = None,
                   vehicle: VehicleProfile | None = None) -> Path:
    """Draw the run and save it as ``path`` (PNG), with ``vehicle``'s body at the start; returns the path."""
    vehicle = vehicle or load_vehicle()
    fig, ax = plt.subplots(figsize=(9, 6.5), dpi=110)
    b = world.bounds
    loaded = load_layers(map_file) if map_file is not None else None
    if loaded is not None:
        layers, (res, size, ox, oy) = loaded
        ax.imshow(map_image(layers), origin="lower", extent=(ox, ox + size, oy, oy + size),
                  interpolation="nearest", zorder=1)
    draw_world_outline(ax, world)
    if len(trajectory):
        ax.plot(trajectory[:, 1], trajectory[:, 2], color="tab:orange", lw=2.0, label="trajectory", zorder=4)
    if plan:
        p = np.array(plan)
        ax.plot(p[:, 0], p[:, 1], "--", color="tab:green", lw=1.6, label="last plan", zorder=3)
    body = vehicle.footprint_in_map(*world.start)
    ax.add_patch(Polygon(body, closed=True, fill=False, ec="black", lw=1.0, zorder=5,
                         label=f"{vehicle.name} body at the start"))
    ax.plot(*world.start[:2], "o", ms=9, mfc="white", mec="black", label="start", zorder=5)
    ax.plot(*world.goal, "*", ms=16, mfc="gold", mec="black", label="goal", zorder=5)
    handles, _ = ax.get_legend_handles_labels()
    handles += [Patch(color=LAYER_COLOURS[k], label=label) for k, label in
                (("stereo", "stereo obstacle"), ("far", "far or unconfirmed stereo obstacle"),
                 ("colour", "colour obstacle"), ("hazard", "hazard"),
                 ("feedback", "feedback point"), ("ground", "seen ground"))]
    ax.legend(handles=handles, loc="upper left", fontsize=7, framealpha=0.9)
    ax.set_xlim(b.xmin, b.xmax)
    ax.set_ylim(b.ymin, b.ymax)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    clearance = summary.get("min_clearance_m")
    ax.set_title(title or (
        f"{summary.get('world')} — {summary.get('mode')}: {summary.get('outcome')} after "
        f"{summary.get('sim_time_s', 0):.0f} s, {summary.get('path_length_m', 0):.1f} m, "
        f"{summary.get('collisions', 0)} collisions, {summary.get('feedback_points', 0)} feedback points, "
        f"min clearance {clearance if clearance is not None else '?'} m"), fontsize=9)
    ax.grid(alpha=0.2)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path
