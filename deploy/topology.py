"""What runs for one mission: the hosts' command lines, from world and options.

The launcher, the network-namespace harness and the experiments all build the
robot from here, so a host is started the same way everywhere: the simulator
with the world, the low-level host with the world's GPS datum and start pose,
both eyes, and the planning host with the goal, the control mode and a map big
enough for the world.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

from deploy.processes import python_module
from deploy.supervisor import HostSpec
from lagr.vehicle.vehicle_profile import VehicleProfile, command_line_name, load_vehicle
from planner_host.modes import DEFAULT_MODE
from sim_bridge.world import World

ROBOT_HOSTS = ("sim", "lowlevel", "eye/left", "eye/right", "planner")
LOCKSTEP_MEMBERS = ("lowlevel", "eye/left", "eye/right", "planner")


@dataclass
class MissionOptions:
    world_path: Path
    world: World
    mode: str = DEFAULT_MODE
    lockstep: bool = True
    rtf: float = 1.0
    seed: int = 0
    map_file: Path = Path("map.npz")
    ns: str | None = None
    log_level: str = "INFO"
    # Zenoh: the endpoint each host connects to, and an optional config per host.
    connect: dict[str, str] = field(default_factory=dict)
    # When set, the simulator is the network's router, listening here, rather than a client of one.
    sim_listen: str | None = None
    zenoh_configs: dict[str, Path] = field(default_factory=dict)
    wrap: dict[str, list[str]] = field(default_factory=dict)  # e.g. ip netns exec per host
    planner_args: list[str] = field(default_factory=list)
    vehicle: VehicleProfile = field(default_factory=load_vehicle)
    # "sim": every host follows the simulator's clock; "wall": each reads its own system clock, as on a robot
    # (free-running at real time, the pairs stamped in wall time)
    clock: str = "sim"
    host_args: dict[str, list[str]] = field(default_factory=dict)  # more options for one host (tests, debugging)


def map_size_for(world: World, margin_m: float = 10.0) -> float:
    """Side of the planner's square map (centred on the origin) covering the world."""
    b = world.bounds
    half = max(abs(b.xmin), abs(b.xmax), abs(b.ymin), abs(b.ymax))
    return float(min(2000.0, max(20.0, math.ceil(2 * half + margin_m))))


def _common(o: MissionOptions, host: str) -> list[str]:
    args = ["--log-level", o.log_level]
    if o.ns:
        args += ["--ns", o.ns]
    if host == "sim" and o.sim_listen:
        args += ["--mode", "router", "--listen", o.sim_listen]
    elif host in o.connect:
        args += ["--connect", o.connect[host]]
    if host in o.zenoh_configs:
        args += ["--zenoh-config", str(o.zenoh_configs[host])]
    if host != "sim":
        args += ["--clock", o.clock] + (["--lockstep"] if o.lockstep else [])
    return args + o.host_args.get(host, [])


def host_specs(o: MissionOptions) -> list[HostSpec]:
    """The robot's hosts for this mission, simulator first."""
    w = o.world
    if o.lockstep:
        timing = ["--lockstep", *[a for h in LOCKSTEP_MEMBERS for a in ("--expect", h)], "--expect-timeout", "180"]
    else:
        timing = ["--rtf", f"{o.rtf:g}"] + (["--camera-stamps", "wall"] if o.clock == "wall" else [])
    lat, lon = w.gps_origin
    x, y, yaw = w.start
    gx, gy = w.goal
    vehicle = ["--vehicle", command_line_name(o.vehicle)]
    eye = [*vehicle, "--image-size", o.vehicle.cameras.image_size]  # the simulator renders the vehicle's rig
    b = w.bounds
    planner = [f"--goal={gx:g},{gy:g}", "--control", o.mode, *vehicle, "--map-size", f"{map_size_for(w):g}",
               f"--area={b.xmin:g},{b.ymin:g},{b.xmax:g},{b.ymax:g}",  # "=": the values may start with "-"
               "--map-file", str(o.map_file), *o.planner_args]
    lowlevel = [*_common(o, "lowlevel"), *vehicle, f"--datum={lat:.9f},{lon:.9f}",
                f"--initial-pose={x:g},{y:g},{yaw:g}",
                "--state-file", str(o.map_file.with_name("lowlevel-state.json"))]
    specs = [
        HostSpec("sim", python_module("sim_bridge", *_common(o, "sim"), "--world", str(o.world_path), *vehicle,
                                      "--seed", str(o.seed), *timing)),
        # A fresh pose for the mission, whatever an earlier run left in the directory (a resumed
        # experiment's interrupted run did: its robot started 25 m off); the pose file then lets
        # a restarted low-level host carry on.
        HostSpec("lowlevel", python_module("lowlevel", *lowlevel, "--fresh-state"),
                 restart_argv=python_module("lowlevel", *lowlevel)),
        HostSpec("eye/left", python_module("eye", *_common(o, "eye/left"), *eye, "--pair", "left")),
        HostSpec("eye/right", python_module("eye", *_common(o, "eye/right"), *eye, "--pair", "right")),
        # A fresh map for the mission; a restarted planner gets its saved map back.
        HostSpec("planner", python_module("planner_host", *_common(o, "planner"), *planner, "--fresh-map"),
                 restart_argv=python_module("planner_host", *_common(o, "planner"), *planner)),
    ]
    for spec in specs:
        spec.wrap = list(o.wrap.get(spec.name, []))
        spec.env.setdefault("PYTHONUNBUFFERED", "1")
    return specs


def ros2_bridge_spec(o: MissionOptions, router: str, domain_id: int | None = None) -> HostSpec:
    """``lagr ros2`` beside the mission: on the sim clock, never in lock-step (no host waits for it)."""
    args = ["--log-level", o.log_level, "--connect", router, "--clock", o.clock, "--vehicle",
            command_line_name(o.vehicle), "--map-size", f"{map_size_for(o.world):g}"]
    if o.ns:
        args += ["--ns", o.ns]
    if domain_id is not None:
        args += ["--ros-domain-id", str(domain_id)]
    spec = HostSpec("ros2", python_module("ros2_bridge", *args))
    spec.env.setdefault("PYTHONUNBUFFERED", "1")
    return spec
