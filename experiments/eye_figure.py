"""What the eye makes of one stereo pair on a rig: the left image, the disparity, the terrain cells seen from
above and the colour cost per pixel, in one figure (docs/eye.md, Your own cameras).

    python3 -m experiments.eye_figure --out docs/results/eye-car-rig.png

renders a pair through a car rig (``sim_bridge.cameras.CAR_RIG``: 1242x375, 0.54 m baseline, 1.65 m up,
level) in a world of rocks 6-15 m ahead and a tree at 17 m (:data:`CAR_RIG_WORLD`, which
``tests/test_eye_rig.py`` checks the eye against) and runs it through the eye's own cycle with every setting
derived from the calibration;
``--calibration FILE --left IMG --right IMG`` does the same for a real pair (the images rectified as the
calibration says, the robot at the origin).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import cv2
import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from eye.geometry import pose_transform  # noqa: E402
from eye.processor import Calibration, EyeProcessor  # noqa: E402
from eye.terrain import FAR_OBSTACLE, GROUND, OBSTACLE  # noqa: E402
from eye.video_source import load_calibration  # noqa: E402
from sim_bridge.cameras import CAR_RIG, CameraRig  # noqa: E402
from sim_bridge.render import Scene  # noqa: E402
from sim_bridge.world import parse_world  # noqa: E402

CAR_RIG_WORLD = """
name: car_rig
gps_origin: {lat: 33.7756, lon: -84.3963}
bounds: {xmin: -5, ymin: -15, xmax: 30, ymax: 15}
start: {x: 0.0, y: 0.0, yaw: 0.0}
goal: {x: 25.0, y: 0.0}
obstacles:
- {kind: rock, polygon: [[6.0, -3.2], [6.6, -3.2], [6.6, -2.6], [6.0, -2.6]], height: 0.6}
- {kind: rock, polygon: [[9.0, 1.6], [9.8, 1.6], [9.8, 2.4], [9.0, 2.4]], height: 1.0}
- {kind: rock, polygon: [[12.0, -1.0], [13.0, -1.0], [13.0, 0.0], [12.0, 0.0]], height: 1.5}
- {kind: rock, polygon: [[14.0, 4.0], [14.8, 4.0], [14.8, 4.8], [14.0, 4.8]], height: 0.4}
- {kind: tree, x: 17.0, y: -2.0, radius: 0.3, height: 4.0}
"""


def rig_calibration(rig: CameraRig, pair: str = "left") -> Calibration:
    """The eye's calibration of one of a simulated rig's pairs (what the simulator sends with its images)."""
    k = rig.intrinsics
    return Calibration(k.width, k.height, k.fx, k.cx, k.cy, rig.params.baseline_m,
                       pose_transform(rig.left_in_base(pair)))


def rendered_pair() -> tuple[np.ndarray, np.ndarray, Calibration, list]:
    """A pair through :data:`sim_bridge.cameras.CAR_RIG` of :data:`CAR_RIG_WORLD`, the robot at the origin."""
    world = parse_world(CAR_RIG_WORLD)
    rig = CameraRig(CAR_RIG)
    left, right = (f.rgb for f in rig.render_pair(Scene(world, 0), (0.0, 0.0, 0.0), "left"))
    return left, right, rig_calibration(rig), world.obstacles


def real_pair(calibration: str, left: str, right: str) -> tuple[np.ndarray, np.ndarray, Calibration, list]:
    stereo = load_calibration(calibration)
    images = []
    for path, (mx, my) in zip((left, right), stereo.maps, strict=True):
        image = cv2.imread(path)
        if image is None:
            raise SystemExit(f"cannot read {path}")
        images.append(cv2.cvtColor(cv2.remap(image, mx, my, cv2.INTER_LINEAR), cv2.COLOR_BGR2RGB))
    return images[0], images[1], stereo.rectified, []


def figure(left: np.ndarray, right: np.ndarray, cal: Calibration, obstacles: list, out: Path) -> str:
    processor = EyeProcessor()
    processor.process(left, right, cal, (0.0, 0.0, 0.0))  # the colour model's first lesson
    result = processor.process(left, right, cal, (0.0, 0.0, 0.0))
    rig = processor.rig
    fig = plt.figure(figsize=(13, 7.5))
    grid = fig.add_gridspec(2, 2, height_ratios=[1, 1.4])
    ax = fig.add_subplot(grid[0, 0])
    ax.imshow(left)
    ax.set_title("left image")
    ax.axis("off")
    ax = fig.add_subplot(grid[0, 1])
    shown = ax.imshow(result.disparity, cmap="magma")
    ax.set_title(f"disparity at {rig.work_size[0]}x{rig.work_size[1]}, 0-{rig.num_disparities} px")
    ax.axis("off")
    fig.colorbar(shown, ax=ax, fraction=0.025, label="px")
    ax = fig.add_subplot(grid[1, 0])
    t = result.terrain
    for kind, colour, label in ((GROUND, "#9c9", "ground"), (FAR_OBSTACLE, "#e90", "far obstacle"),
                                (OBSTACLE, "#c00", "obstacle")):
        chosen = t.kind == kind
        ax.scatter(t.y[chosen], t.x[chosen], s=3, c=colour, label=label, marker="s")
    for solid in obstacles:
        if hasattr(solid, "polygon"):
            poly = np.array([*solid.polygon, solid.polygon[0]])
            ax.plot(poly[:, 1], poly[:, 0], "k-", lw=0.8)
        else:
            ax.add_patch(plt.Circle((solid.y, solid.x), solid.radius, fill=False, color="k", lw=0.8))
    ax.set_xlim(10, -10)
    ax.set_ylim(0, rig.max_range_m + 1)
    ax.set_aspect("equal")
    ax.set_xlabel("left of the robot (m)")
    ax.set_ylabel("ahead (m)")
    ax.set_title(f"terrain cells to {rig.max_range_m:g} m (true outlines in black)")
    ax.legend(loc="upper right", markerscale=3, fontsize=8)
    ax = fig.add_subplot(grid[1, 1])
    step = processor.params.step
    cost = result.cost_image.reshape(len(range(0, rig.work_size[1], step)), -1)
    shown = ax.imshow(cost, cmap="RdYlGn_r", vmin=0, vmax=1)
    ax.set_title(f"colour cost (learnt within {rig.label_range_m:g} m; "
                 f"{processor.model.updates} updates)")
    ax.axis("off")
    fig.colorbar(shown, ax=ax, fraction=0.025, label="P(not traversable)")
    fig.suptitle(f"{cal.width}x{cal.height}, {cal.fx:.0f} px, {cal.baseline:g} m baseline, "
                 f"{cal.left_in_base[2, 3]:.2f} m up: {rig.describe()}", fontsize=8)
    fig.tight_layout()
    out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out, dpi=90)
    plt.close(fig)
    return rig.describe()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python3 -m experiments.eye_figure", description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path, default=Path("docs/results/eye-car-rig.png"))
    parser.add_argument("--calibration", help="a real pair's calibration file (lagr calibrate stereo's)")
    parser.add_argument("--left", help="the real pair's left image")
    parser.add_argument("--right", help="the real pair's right image")
    args = parser.parse_args(argv)
    if args.calibration:
        if not (args.left and args.right):
            parser.error("--calibration needs --left and --right")
        pair = real_pair(args.calibration, args.left, args.right)
    else:
        pair = rendered_pair()
    print(figure(*pair, args.out))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
