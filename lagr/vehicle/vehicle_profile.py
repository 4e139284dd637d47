"""Vehicle profiles: everything the stack needs to know about a robot base, in one YAML file.

A profile gives the body (length, width, height, mass, where the turning
axis sits), the wheels (track, radius), the limits (speed, acceleration,
yaw rate), the controllers' safety margin, the CAN protocol and bitrate the
base speaks (with the DBC that declares its frames), and which sensors the
base itself provides, and optionally its stereo cameras (``cameras``: image size, field of view,
baseline, mount; the simulator's rig when absent). The planner's optimistic circle and pessimistic
inflation, the controllers' swept footprint, the simulator's body, the
low-level host's command limits and the mission's clearance all come from
it. Shipped profiles live in ``lagr/vehicle/vehicles/``; ``--vehicle NAME|PATH``
picks one (default ``lagr``, the paper's robot). A file with a missing or
impossible value is refused with one line naming the file and the field.

``base_link`` is the turning axis: the body reaches ``front_m`` ahead of it
and ``rear_m`` behind it.
"""

from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from functools import cache
from pathlib import Path

import numpy as np

from lagr.hosting.yaml_fields import FieldReader, parse_yaml, resolve_shipped, shipped_names

DEFAULT_VEHICLE = "lagr"
PROTOCOLS = ("lagr", "agilex_v2")  # the CAN protocols the low-level host and the simulator speak
SENSORS = ("wheel_odometry", "imu", "gps", "bumper", "motor_currents", "estop", "rc")
_SECTIONS = {"name", "description", "body", "wheels", "limits", "safety_margin_m", "can", "sensors", "cameras"}
_CAMERA_FIELDS = {"width", "height", "hfov_deg", "baseline_m", "mount_x_m", "mount_z_m", "pitch_deg", "pair_yaw_deg"}


@dataclass(frozen=True)
class CameraMount:
    """The robot's two stereo pairs (left and right, mirrored): image size, horizontal field of view, baseline,
    where the pair's middle sits ahead of ``base_link`` and above the ground, pitched down, yawed out."""

    width: int = 320
    height: int = 240
    hfov_deg: float = 66.0
    baseline_m: float = 0.12
    mount_x_m: float = 0.05
    mount_z_m: float = 1.0
    pitch_deg: float = 12.0
    pair_yaw_deg: float = 20.0

    @property
    def image_size(self) -> str:
        return f"{self.width}x{self.height}"


class VehicleError(ValueError):
    """A profile that cannot be used: the message names the file and the field."""


@dataclass(frozen=True)
class VehicleProfile:
    name: str
    description: str
    length_m: float
    width_m: float
    height_m: float
    mass_kg: float
    axis_from_front_m: float  # the turning axis (base_link), this far behind the body's front
    track_m: float  # drive wheel centres, left to right
    wheel_radius_m: float
    top_speed_mps: float
    max_accel_mps2: float  # per wheel
    max_yaw_rate_rps: float
    safety_margin_m: float  # the controllers veto what the body grown by this would hit
    protocol: str
    dbc: Path
    bitrate: int
    sensors: tuple[str, ...]
    source: str = ""
    cameras: CameraMount = CameraMount()  # the simulator's rig unless the profile says otherwise

    @property
    def front_m(self) -> float:
        return self.axis_from_front_m

    @property
    def rear_m(self) -> float:
        return self.length_m - self.axis_from_front_m

    @property
    def optimistic_radius_m(self) -> float:
        """The planner's optimistic footprint: the circle the body's width spans (paper §III-A)."""
        return self.width_m / 2.0

    @property
    def circumscribed_radius_m(self) -> float:
        """The circle the body sweeps turning in place: what a pessimistic planner grows obstacles by."""
        return math.hypot(max(self.front_m, self.rear_m), self.width_m / 2.0)

    def has(self, sensor: str) -> bool:
        return sensor in self.sensors

    def body_corners(self, margin: float = 0.0) -> np.ndarray:
        """The body rectangle in base_link, grown by ``margin``: 4×2, CCW from front-left."""
        front, rear, half = self.front_m + margin, self.rear_m + margin, self.width_m / 2.0 + margin
        return np.array([[front, half], [-rear, half], [-rear, -half], [front, -half]])

    def footprint_in_map(self, x: float, y: float, yaw: float, margin: float = 0.0) -> np.ndarray:
        """Body corners in the map frame for a robot at (x, y, yaw)."""
        c, s = math.cos(yaw), math.sin(yaw)
        return self.body_corners(margin) @ np.array([[c, s], [-s, c]]) + np.array([x, y])

    def wheel_speeds(self, v: float, omega: float) -> tuple[float, float]:
        """Left and right wheel ground speeds for the body twist (v, ω)."""
        half = self.track_m / 2.0
        return v - omega * half, v + omega * half

    def twist(self, left: float, right: float) -> tuple[float, float]:
        """The body twist (v, ω) of left and right wheel ground speeds."""
        return (left + right) / 2.0, (right - left) / self.track_m


def shipped_vehicles() -> list[str]:
    return shipped_names("lagr.vehicle", "vehicles")


def resolve_vehicle_path(name_or_path: str) -> Path:
    return resolve_shipped(name_or_path, "lagr.vehicle", "vehicles", "vehicle", VehicleError)


@cache
def load_vehicle(name_or_path: str = DEFAULT_VEHICLE) -> VehicleProfile:
    """A profile by shipped name or by path; raise VehicleError on any mistake."""
    path = resolve_vehicle_path(name_or_path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise VehicleError(f"{path}: cannot read vehicle profile: {exc.strerror}") from None
    return parse_vehicle(text, str(path), path.parent)


def parse_vehicle(text: str, source: str = "<vehicle>", folder: Path | None = None) -> VehicleProfile:
    data = parse_yaml(text, source, VehicleError)
    r = FieldReader(source, VehicleError)
    if data is None:
        r.fail("(top level)", "the file is empty")
    data = r.mapping(data, "(top level)")
    r.only(data, _SECTIONS, "(top level)")
    body, wheels, limits, bus = (r.section(data, key) for key in ("body", "wheels", "limits", "can"))
    r.only(body, {"length_m", "width_m", "height_m", "mass_kg", "axis_from_front_m"}, "body")
    r.only(wheels, {"track_m", "radius_m"}, "wheels")
    r.only(limits, {"top_speed_mps", "max_accel_mps2", "max_yaw_rate_rps"}, "limits")
    r.only(bus, {"protocol", "dbc", "bitrate"}, "can")
    length = r.number(body, "length_m", "body", positive=True, high=10.0)
    width = r.number(body, "width_m", "body", positive=True, high=10.0)
    bitrate = r.number(bus, "bitrate", "can", low=10_000, high=1_000_000)
    if bitrate != int(bitrate):
        r.fail("can.bitrate", f"must be a whole number of bit/s, got {bus['bitrate']!r}")
    dbc_name = r.string(bus, "dbc", "can")
    dbc = (folder or Path(".")) / dbc_name
    if not dbc.is_file():
        r.fail("can.dbc", f"no such file {str(dbc)!r}")
    vehicle = VehicleProfile(
        name=r.string(data, "name"),
        description=str(data.get("description", "")),
        length_m=length,
        width_m=width,
        height_m=r.number(body, "height_m", "body", positive=True, high=10.0),
        mass_kg=r.number(body, "mass_kg", "body", positive=True, high=10000.0),
        axis_from_front_m=r.number(body, "axis_from_front_m", "body", low=0.0, high=length),
        track_m=r.number(wheels, "track_m", "wheels", positive=True, high=width),
        wheel_radius_m=r.number(wheels, "radius_m", "wheels", positive=True, high=2.0),
        top_speed_mps=r.number(limits, "top_speed_mps", "limits", positive=True, high=10.0),
        max_accel_mps2=r.number(limits, "max_accel_mps2", "limits", positive=True, high=20.0),
        max_yaw_rate_rps=r.number(limits, "max_yaw_rate_rps", "limits", positive=True, high=20.0),
        safety_margin_m=r.number(data, "safety_margin_m", low=0.0, high=2.0),
        protocol=r.choice(bus, "protocol", PROTOCOLS, "can"),
        dbc=dbc,
        bitrate=int(bitrate),
        sensors=r.names(data, "sensors", SENSORS),
        source=source,
        cameras=_cameras(r, data),
    )
    return vehicle


def _cameras(r: FieldReader, data: dict) -> CameraMount:
    if "cameras" not in data:
        return CameraMount()
    cams = r.section(data, "cameras")
    r.only(cams, _CAMERA_FIELDS, "cameras")
    size = {}
    for key, low, high in (("width", 64, 1280), ("height", 48, 960)):
        value = r.number(cams, key, "cameras", low=low, high=high)
        if value != int(value):
            r.fail(f"cameras.{key}", f"must be a whole number of pixels, got {cams[key]!r}")
        size[key] = int(value)
    return CameraMount(
        **size,
        hfov_deg=r.number(cams, "hfov_deg", "cameras", low=10.0, high=150.0),
        baseline_m=r.number(cams, "baseline_m", "cameras", positive=True, high=2.0),
        mount_x_m=r.number(cams, "mount_x_m", "cameras", low=-5.0, high=5.0),
        mount_z_m=r.number(cams, "mount_z_m", "cameras", positive=True, high=5.0),
        pitch_deg=r.number(cams, "pitch_deg", "cameras", low=-30.0, high=60.0),
        pair_yaw_deg=r.number(cams, "pair_yaw_deg", "cameras", low=0.0, high=90.0),
    )


def command_line_name(vehicle: VehicleProfile) -> str:
    """What ``--vehicle`` takes for this profile: its name if it is a shipped one, else its file."""
    if vehicle.name in shipped_vehicles() and load_vehicle(vehicle.name) == vehicle:
        return vehicle.name
    return str(Path(vehicle.source).resolve())


def vehicle_argument(text: str) -> VehicleProfile:
    """An argparse type: a vehicle profile by shipped name or path, refused in one line."""
    try:
        return load_vehicle(text)
    except VehicleError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None


def add_vehicle_argument(parser: argparse.ArgumentParser | argparse._ArgumentGroup) -> None:
    parser.add_argument("--vehicle", type=vehicle_argument, default=DEFAULT_VEHICLE, metavar="NAME|PATH",
                        help=f"vehicle profile: {', '.join(shipped_vehicles())} or a profile's YAML "
                             f"(default {DEFAULT_VEHICLE}; see docs/vehicles.md)")
