"""The simulated vehicle in a pymunk world: body, drive wheels, traction, contacts.

Top-down rigid-body physics at a fixed step (200 Hz by default). The body is
the vehicle profile's rectangle about its turning axis (``lagr``: 0.90 × 0.60 m,
the axis just behind the front); the drive wheels sit on that axis, a track
apart. The LAGR robot's rear casters roll freely; a skid-steer base that turns
about its centre drives on all its weight. Each drive wheel
has a motor (first-order lag toward its speed set-point, force-limited) and a
tyre whose grip is limited by friction (μ·N, lower in mud): push the robot
against a log and the body stops while the wheels spin — slip — with the
motor currents near their limit. Obstacles are static pymunk shapes; any
contact of the body with one is a ground-truth collision, and contact on the
front face closes the bump switch.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import pymunk

from lagr.vehicle.vehicle_profile import VehicleProfile, load_vehicle
from sim_bridge.world import Log, Rock, Round, World

GRAVITY = 9.81


def _clip(x: float, lo: float, hi: float) -> float:
    """``np.clip`` for one float, to the bit, without numpy's call cost (the step runs 200 times a
    sim second on the tick's critical path)."""
    return min(max(x, lo), hi)


@dataclass
class VehicleParams:
    """Physical constants of the simulated vehicle (SI units)."""

    mass: float = field(default_factory=lambda: load_vehicle().mass_kg)
    motor_lag_s: float = 0.08  # first-order lag of the wheel speed loop
    motor_force_max: float = 260.0  # per wheel, at the tyre; above grass grip so a stall slips
    wheel_inertia: float = 12.0  # reflected inertia of wheel + gearbox, as a mass at the tyre (kg)
    tyre_stiffness: float = 1500.0  # N per m/s of longitudinal slip
    lateral_stiffness: float = 3000.0  # N per m/s of sideways slip (drive wheels only)
    caster_drag: float = 15.0  # N per m/s, rolling resistance of the rear casters
    drive_axle_load: float = 0.55  # share of the weight on the drive wheels
    friction: dict[str, float] = field(default_factory=lambda: {"grass": 0.8, "dirt": 0.7, "mud": 0.22})
    mud_drag: float = 220.0  # N per m/s of body speed while in mud
    current_idle_a: float = 0.8
    current_per_newton: float = 0.11  # 260 N -> about 29 A
    top_speed: float = field(default_factory=lambda: load_vehicle().top_speed_mps)

    @classmethod
    def for_vehicle(cls, vehicle: VehicleProfile) -> VehicleParams:
        """The physics of ``vehicle``'s base. A base that turns about its centre is a skid-steer
        on four driven wheels: no casters to drag, the whole weight on the driven wheels."""
        params = cls(mass=vehicle.mass_kg, top_speed=vehicle.top_speed_mps)
        if vehicle.front_m >= vehicle.rear_m:
            params.caster_drag, params.drive_axle_load = 0.0, 1.0
        return params


@dataclass
class WheelState:
    speed: float = 0.0  # tyre surface speed (m/s); encoders count this
    target: float = 0.0
    force: float = 0.0  # motor force at the tyre (N)
    traction: float = 0.0  # force the ground takes (N)
    distance: float = 0.0  # cumulative wheel travel (m)

    def current(self, params: VehicleParams) -> float:
        return params.current_idle_a * (abs(self.target) > 1e-3 or abs(self.speed) > 1e-3) + \
            params.current_per_newton * abs(self.force)


COLLISION_ROBOT = 1
COLLISION_OBSTACLE = 2


def obstacle_shapes(space: pymunk.Space, world: World) -> list[pymunk.Shape]:
    shapes: list[pymunk.Shape] = []
    body = space.static_body
    for index, obstacle in enumerate(world.obstacles):
        if isinstance(obstacle, Round):
            shape = pymunk.Circle(body, obstacle.radius, (obstacle.x, obstacle.y))
        elif isinstance(obstacle, Log):
            shape = pymunk.Segment(body, obstacle.start, obstacle.end, obstacle.radius)
        elif isinstance(obstacle, Rock):
            shape = pymunk.Poly(body, obstacle.polygon)
        else:  # pragma: no cover - the loader admits only these kinds
            continue
        shape.friction = 0.6
        shape.elasticity = 0.0
        shape.collision_type = COLLISION_OBSTACLE
        shape.obstacle_index = index
        shapes.append(shape)
    space.add(*shapes)
    return shapes


class Vehicle:
    """The simulated vehicle; ``step(dt)`` advances it, its fields are the truth."""

    def __init__(self, world: World, params: VehicleParams | None = None,
                 vehicle: VehicleProfile | None = None) -> None:
        self.world = world
        self.vehicle = vehicle or load_vehicle()
        self.params = params or VehicleParams.for_vehicle(self.vehicle)
        self.space = pymunk.Space()
        self.space.gravity = (0.0, 0.0)
        self.space.iterations = 20
        self.obstacles = obstacle_shapes(self.space, world)
        corners = [tuple(c) for c in self.vehicle.body_corners()]
        centroid = (float(np.mean([c[0] for c in corners])), 0.0)
        moment = pymunk.moment_for_box(self.params.mass, (self.vehicle.length_m, self.vehicle.width_m))
        moment += self.params.mass * centroid[0] ** 2  # parallel axis: base_link is not the centroid
        self.body = pymunk.Body(self.params.mass, moment)
        self.body.center_of_gravity = centroid
        x, y, yaw = world.start
        self.body.position = (x, y)
        self.body.angle = yaw
        self.shape = pymunk.Poly(self.body, corners)
        self.shape.friction = 0.6
        self.shape.collision_type = COLLISION_ROBOT
        self.space.add(self.body, self.shape)
        self.left = WheelState()
        self.right = WheelState()
        self.time = 0.0
        self.in_contact = False
        self.bumper = False
        self.collisions = 0  # rising edges of contact
        self.contact_points: list[tuple[float, float]] = []
        self.contact_obstacles: set[int] = set()
        self._prev_velocity = (0.0, 0.0)
        self.accel_body = np.zeros(2)

    # --- state -----------------------------------------------------------------

    @property
    def pose(self) -> tuple[float, float, float]:
        x, y = self.body.position
        return float(x), float(y), float(self.body.angle)

    @property
    def yaw_rate(self) -> float:
        return float(self.body.angular_velocity)

    def velocity_body(self) -> tuple[float, float]:
        """Velocity of base_link in the body frame (forward, left)."""
        v = self.body.velocity_at_local_point((0.0, 0.0))
        c, s = math.cos(self.body.angle), math.sin(self.body.angle)
        return float(c * v.x + s * v.y), float(-s * v.x + c * v.y)

    def ground_kind(self) -> str:
        x, y, _ = self.pose
        return self.world.zone_at(x, y)

    # --- control -----------------------------------------------------------------

    def set_wheel_targets(self, left: float, right: float) -> None:
        top = self.params.top_speed
        self.left.target = _clip(left, -top, top) if math.isfinite(left) else 0.0
        self.right.target = _clip(right, -top, top) if math.isfinite(right) else 0.0

    # --- physics -----------------------------------------------------------------

    def _drive_wheel(self, wheel: WheelState, lateral_offset: float, mu: float, dt: float) -> None:
        p = self.params
        grip = mu * GRAVITY * p.mass * p.drive_axle_load / 2.0
        point = (0.0, lateral_offset)
        v_world = self.body.velocity_at_local_point(point)
        c, s = math.cos(self.body.angle), math.sin(self.body.angle)
        v_long = c * v_world.x + s * v_world.y
        v_lat = -s * v_world.x + c * v_world.y
        # tyre: longitudinal force from slip, capped by grip
        traction = _clip(p.tyre_stiffness * (wheel.speed - v_long), -grip, grip)
        lateral = _clip(-p.lateral_stiffness * v_lat, -grip, grip)
        # motor: lag toward the set-point, force-limited, feeding the traction it must hold
        demand = p.wheel_inertia * (wheel.target - wheel.speed) / p.motor_lag_s + traction
        wheel.force = _clip(demand, -p.motor_force_max, p.motor_force_max)
        wheel.traction = traction
        if abs(traction) < grip:
            # implicit in the tyre force: the stiff tyre stays stable at the physics step
            k = p.tyre_stiffness * dt / p.wheel_inertia
            wheel.speed = (wheel.speed + dt * wheel.force / p.wheel_inertia + k * v_long) / (1.0 + k)
        else:  # sliding: the ground takes only what grip allows
            wheel.speed += (wheel.force - traction) * dt / p.wheel_inertia
        wheel.distance += wheel.speed * dt
        self.body.apply_force_at_local_point((traction, lateral), point)

    def step(self, dt: float) -> None:
        p = self.params
        kind = self.ground_kind()
        mu = p.friction.get(kind, p.friction["grass"])
        half = self.vehicle.track_m / 2.0
        self._drive_wheel(self.left, half, mu, dt)
        self._drive_wheel(self.right, -half, mu, dt)
        # casters and mud resist motion of the whole body
        velocity = self.body.velocity_at_local_point((-0.6, 0.0))
        c, s = math.cos(self.body.angle), math.sin(self.body.angle)
        v_long = c * velocity.x + s * velocity.y
        self.body.apply_force_at_local_point((-p.caster_drag * v_long, 0.0), (-0.6, 0.0))
        if kind == "mud":
            v = self.body.velocity
            self.body.apply_force_at_world_point((-p.mud_drag * v.x, -p.mud_drag * v.y), self.body.local_to_world(
                self.body.center_of_gravity))
        self.space.step(dt)
        self.time += dt
        self._update_contacts()
        vx, vy = self.body.velocity
        ax, ay = (vx - self._prev_velocity[0]) / dt, (vy - self._prev_velocity[1]) / dt
        self._prev_velocity = (vx, vy)
        self.accel_body = np.array([c * ax + s * ay, -s * ax + c * ay])

    def _update_contacts(self) -> None:
        points: list[tuple[float, float]] = []
        obstacles: set[int] = set()

        def collect(arbiter: pymunk.Arbiter) -> None:
            for shape in arbiter.shapes:
                index = getattr(shape, "obstacle_index", None)
                if index is not None:
                    obstacles.add(index)
            for contact in arbiter.contact_point_set.points:
                if contact.distance <= 0.005:
                    points.append((float(contact.point_a.x), float(contact.point_a.y)))

        self.body.each_arbiter(collect)
        touching = bool(points)
        if touching and not self.in_contact:
            self.collisions += 1
        self.in_contact = touching
        self.contact_points = points
        self.contact_obstacles = obstacles
        front = self.vehicle.front_m - 0.05
        self.bumper = any(self.body.world_to_local(p).x >= front for p in points)
