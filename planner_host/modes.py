"""The control modes: the paper's four experiments and the pessimistic baseline, declared once.

A mode says which controllers vote (by their names in
:data:`planner_host.controllers.CONTROLLERS`), with which footprint the global
planner plans (or that there is no planner), and whether vetoes of the plan
feed back into the map. The planning host, the arbiter, ``lagr up``, the
experiments and the docs all read :data:`MODES`; nothing branches on a
mode's name.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

from lagr.vehicle.vehicle_profile import VehicleProfile
from planner_host import controllers

# The reactive controllers: avoid and veto on stereo obstacles and on colour obstacles.
REACTIVE = ("avoid-stereo", "avoid-colour", "veto-stereo", "veto-colour")

# The footprints the planner may plan with: the radius it grows every lethal cell by, for a body.
FOOTPRINTS: Mapping[str, Callable[[VehicleProfile], float]] = {
    "optimistic": lambda v: v.optimistic_radius_m,  # the circle inside the body: optimistic about gaps
    "pessimistic": lambda v: v.circumscribed_radius_m,  # the circle round the body: never too narrow
}


@dataclass(frozen=True)
class Expectation:
    """What the paper found of a mode in its cul-de-sac (§V), and the check of a results row against it."""

    text: str
    holds: Callable[[Mapping], bool]  # of a results row: runs, goal_pct, collision_runs


@dataclass(frozen=True)
class ControlMode:
    name: str
    summary: str  # one line, for --help and the docs
    controllers: tuple[str, ...]
    planner: str | None  # the planner's footprint (a FOOTPRINTS key), or None: no global planner
    feedback: bool  # vetoes of the plan's direction become intraversable points in the map
    in_paper: bool  # one of the paper's four experiments (lagr experiment paper), in the paper's order
    expected: Expectation | None = None  # the paper's outcome in the cul-de-sac

    @property
    def plans(self) -> bool:
        return self.planner is not None

    def inflation_m(self, vehicle: VehicleProfile) -> float:
        """The radius the planner grows lethal cells by for ``vehicle`` (the optimistic circle's without a planner)."""
        return FOOTPRINTS[self.planner or "optimistic"](vehicle)

    def build_controllers(self, settings: Mapping | None = None,
                          vehicle: VehicleProfile | None = None) -> list[controllers.Controller]:
        return controllers.build(self.controllers, settings, vehicle)


_STUCK_SAFE = Expectation("never reaches the goal, never collides",
                          lambda r: r["goal_pct"] == 0 and r["collision_runs"] == 0)

MODES: Mapping[str, ControlMode] = {m.name: m for m in (
    ControlMode("planner-only", "follow the optimistic plan, nothing reactive", ("follow-plan",),
                "optimistic", feedback=False, in_paper=True,
                expected=Expectation("collides in >= 90 % of runs", lambda r: r["collision_runs"] >= 0.9 * r["runs"])),
    ControlMode("reactive-only", "head for the goal with the reactive avoid and veto controllers, no planner",
                ("goal-heading", *REACTIVE), None, feedback=False, in_paper=True, expected=_STUCK_SAFE),
    ControlMode("planner-reactive", "the optimistic plan voted on with the reactive controllers",
                ("follow-plan", *REACTIVE), "optimistic", feedback=False, in_paper=True, expected=_STUCK_SAFE),
    ControlMode("feedback", "planner-reactive, and vetoes of the plan fed back into the map (the paper's method)",
                ("follow-plan", *REACTIVE), "optimistic", feedback=True, in_paper=True,
                expected=Expectation("reaches the goal in >= 90 % of runs, no collision",
                                     lambda r: r["goal_pct"] >= 90 and r["collision_runs"] == 0)),
    ControlMode("pessimistic", "planner-reactive with a planner that grows obstacles by the whole body (baseline)",
                ("follow-plan", *REACTIVE), "pessimistic", feedback=False, in_paper=False),
)}
PAPER_MODES = tuple(name for name, m in MODES.items() if m.in_paper)  # in the paper's order
DEFAULT_MODE = "feedback"


def mode(name: str) -> ControlMode:
    """The mode called ``name``; ValueError naming the modes for any other."""
    try:
        return MODES[name]
    except KeyError:
        raise ValueError(f"unknown mode {name!r}; modes: {', '.join(MODES)}") from None


def help_text() -> str:
    """The modes, one line each, for an option's --help."""
    return "; ".join(f"{name}: {m.summary}" for name, m in MODES.items())
