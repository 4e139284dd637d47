"""Every Zenoh key expression of the system, built from one namespace prefix.

No other module spells a key: they all call these functions, so the table in
``docs/architecture.md`` and this module are the whole wire map. The prefix
(default ``lagr``) lets several robots share one Zenoh network; ``--ns`` and
the ``LAGR_NS`` environment variable override it.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass

DEFAULT_NS = "lagr"
PAIRS = ("left", "right")
_SEGMENT = re.compile(r"^[A-Za-z0-9_\-]+$")


class KeyExprError(ValueError):
    """A namespace or key segment that Zenoh would misread."""


def resolve_namespace(ns: str | None = None) -> str:
    """The namespace: the argument, else ``LAGR_NS``, else ``lagr``."""
    value = ns or os.environ.get("LAGR_NS") or DEFAULT_NS
    value = value.strip("/")
    if not value or not all(_SEGMENT.match(part) for part in value.split("/")):
        raise KeyExprError(
            f"invalid namespace {value!r}: use letters, digits, '_' and '-' separated by '/'"
        )
    return value


def _segment(value: str, what: str) -> str:
    if not _SEGMENT.match(value):
        raise KeyExprError(f"invalid {what} {value!r}: use letters, digits, '_' and '-'")
    return value


@dataclass(frozen=True)
class Keys:
    """The keys of one robot, under namespace ``ns``."""

    ns: str = DEFAULT_NS

    @classmethod
    def resolve(cls, ns: str | None = None) -> Keys:
        return cls(resolve_namespace(ns))

    def everything(self) -> str:
        return f"{self.ns}/**"

    # time
    def clock(self) -> str:
        return f"{self.ns}/clock"

    def lockstep_done(self, host: str) -> str:
        return f"{self.ns}/lockstep/done/{host}"

    def lockstep_done_all(self) -> str:
        return f"{self.ns}/lockstep/done/**"

    # simulator
    def stereo(self, pair: str) -> str:
        return f"{self.ns}/sim/camera/{_segment(pair, 'pair')}/stereo"

    def truth(self, what: str) -> str:
        return f"{self.ns}/sim/truth/{what}"

    def sim_control(self) -> str:
        return f"{self.ns}/sim/control"

    def time_reference(self) -> str:
        """The low-level host's clock, answering time exchanges (``lagr.timing.time_sync``)."""
        return f"{self.ns}/time/reference"

    def lockstep_member(self, host: str) -> str:
        return f"{self.ns}/lockstep/member/{host}"

    def lockstep_member_all(self) -> str:
        return f"{self.ns}/lockstep/member/**"

    def host_from_member(self, key: str) -> str:
        return key.removeprefix(f"{self.ns}/lockstep/member/")

    def host_from_done(self, key: str) -> str:
        return key.removeprefix(f"{self.ns}/lockstep/done/")

    def camera_all(self) -> str:
        return f"{self.ns}/sim/camera/**"

    def truth_images(self) -> list[str]:
        return [f"{self.ns}/sim/truth/*/depth", f"{self.ns}/sim/truth/*/label"]

    def sim_all(self) -> str:
        return f"{self.ns}/sim/**"

    def truth_all(self) -> str:
        return f"{self.ns}/sim/truth/**"

    # CAN
    def can(self, channel: str) -> str:
        return f"{self.ns}/can/{_segment(channel, 'CAN channel')}"

    def can_all(self) -> str:
        return f"{self.ns}/can/**"

    # CAN buses' membership of a channel (liveliness tokens and their acknowledgements: lagr.vehicle.can_members)
    def can_member(self, channel: str, member: str) -> str:
        return f"{self.ns}/canbus/{_segment(channel, 'CAN channel')}/{_segment(member, 'CAN bus id')}"

    def can_members(self, channel: str) -> str:
        return f"{self.ns}/canbus/{_segment(channel, 'CAN channel')}/*"

    def can_ack(self, channel: str, member: str, newcomer: str) -> str:
        return f"{self.can_member(channel, member)}/seen/{_segment(newcomer, 'CAN bus id')}"

    def can_acks(self, channel: str, member: str) -> str:
        return f"{self.can_member(channel, member)}/seen/*"

    # low-level host
    def odom(self) -> str:
        return f"{self.ns}/lowlevel/odom"

    def imu(self) -> str:
        return f"{self.ns}/lowlevel/imu"

    def gps(self) -> str:
        return f"{self.ns}/lowlevel/gps"

    def hazard(self) -> str:
        return f"{self.ns}/lowlevel/hazard"

    # eyes
    def terrain(self, pair: str) -> str:
        return f"{self.ns}/eye/{_segment(pair, 'pair')}/terrain"

    def traversability(self, pair: str) -> str:
        return f"{self.ns}/eye/{_segment(pair, 'pair')}/traversability"

    # planning host
    def map(self) -> str:
        return f"{self.ns}/planner/map"

    def map_update(self) -> str:
        return f"{self.ns}/planner/map/update"

    def path(self) -> str:
        return f"{self.ns}/planner/path"

    def votes(self) -> str:
        return f"{self.ns}/planner/votes"

    def feedback(self) -> str:
        return f"{self.ns}/planner/feedback"

    def cmd(self) -> str:
        return f"{self.ns}/planner/cmd"

    # mission
    def goal(self) -> str:
        return f"{self.ns}/goal"

    # every host
    def status(self, host: str) -> str:
        return f"{self.ns}/{host}/status"

    def status_all(self) -> str:
        return f"{self.ns}/**/status"

    def host_from_status(self, key: str) -> str:
        return key.removeprefix(f"{self.ns}/").removesuffix("/status")

    def under_host(self, host: str) -> str:
        """Every key under a host's own name (its status and its outputs)."""
        return f"{self.ns}/{host}/**"

    def alive(self, host: str) -> str:
        return f"{self.ns}/alive/{host}"

    def alive_all(self) -> str:
        return f"{self.ns}/alive/**"

    def host_from_alive(self, key: str) -> str:
        return key.removeprefix(f"{self.ns}/alive/")

    # derived topics for viewers (lagr view, lagr bag add-view)
    def view(self, what: str) -> str:
        return f"{self.ns}/view/{what}"

    # benchmarks and tests
    def bench(self, what: str) -> str:
        return f"{self.ns}/bench/{what}"

    def bench_all(self) -> str:
        return f"{self.ns}/bench/**"
