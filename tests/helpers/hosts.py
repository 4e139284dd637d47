"""The robot's hosts as lock-step processes on a test's router, with the command lines a launch gives them."""

from __future__ import annotations

from deploy.processes import Child, python_module

DATUM = "33.7756,-84.3963"  # the test worlds' gps_origin


def lockstep_sim(router: str, world: str, expect: list[str], duration: float) -> Child:
    """The simulator in lock-step, waiting for ``expect`` before its first tick."""
    return Child(python_module("sim_bridge", "--connect", router, "--world", world, "--lockstep",
                               *[a for host in expect for a in ("--expect", host)], "--duration", f"{duration:g}"),
                 name="sim")


def lockstep_lowlevel_and_eyes(router: str) -> list[Child]:
    """The low-level host (starting at the origin) and both eyes, on the sim clock in lock-step."""
    return [
        Child(python_module("lowlevel", "--connect", router, "--clock", "sim", "--lockstep", "--datum", DATUM,
                            "--initial-pose", "0,0,0"), name="lowlevel"),
        *[Child(python_module("eye", "--pair", pair, "--connect", router, "--clock", "sim", "--lockstep"),
                name=f"eye/{pair}") for pair in ("left", "right")],
    ]
