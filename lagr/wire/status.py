"""A host's status, declared once: every field each kind of host reports, with its type.

Every host publishes a ``diagnostic_msgs/DiagnosticArray`` on ``<ns>/<host>/status`` at 1 Hz (so ROS 2's
diagnostics tools read it too). It holds two ``DiagnosticStatus``: ``<host>``, the host's fields, and
``<host>/counters``, what the host has counted (``Host.count``: messages in and out, dropped, malformed, and
each host's own kinds), every value a whole number. ``DiagnosticStatus`` carries only strings; this module is
the one place that says what each string is: :data:`FIELDS` (the fields every host has) and
:data:`ROLE_FIELDS` (a kind of host's own, by its role: the first part of its name, ``eye`` for
``eye/left``). :func:`encode` writes typed values (``True``/``False`` as ``true``/``false``, a missing value
as no key) and refuses an undeclared field or a value of the wrong type; :func:`decode` gives them back
typed, and refuses a malformed sample in one line (:class:`StatusError`), which a reader drops and counts.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any

ARRAY = "diagnostic_msgs/msg/DiagnosticArray"
COUNTERS_SUFFIX = "/counters"


@dataclass(frozen=True)
class Field:
    name: str
    kind: type  # bool, int, float or str
    doc: str
    digits: int | None = None  # a float's decimals on the wire


def _fields(*fields: Field) -> dict[str, Field]:
    return {f.name: f for f in fields}


# Every host: the framework's own (lagr.hosting.host.Host) and the clock's agreement with the reference (time_sync).
FIELDS = _fields(
    Field("uptime_s", float, "seconds since the host started", 1),
    Field("pid", int, "its process id"),
    Field("clock_epoch", int, "how often its clock jumped back (a replay restarting)"),
    Field("time_s", float, "its clock's time now", 3),
    Field("scheduling", str, "its threads' scheduling policy (other, or fifo PRIORITY)"),
    Field("cpu_latency_us", int, "the CPU wake-up latency it holds the machine to, if any"),
    Field("clock_offset", str, "its clock against the low-level host's: ok, warn, over, settling, unknown; "
                               "reference (the low-level host), sim clock, n/a"),
    Field("clock_offset_ms", float, "its clock minus the low-level host's", 2),
    Field("clock_offset_uncertainty_ms", float, "the most that estimate can be off", 2),
    Field("clock_offset_settled", bool, "whether the estimate is judged by itself"),
    Field("clock_offset_unanswered", int, "time exchanges the reference did not answer"),
)

ROLE_FIELDS: Mapping[str, dict[str, Field]] = {
    "planner": _fields(
        Field("mode", str, "the control mode"),
        Field("blind", bool, "stopped: no eye has mapped for a second"),
        Field("lag_ms_p50", float, "a pair's exposure to the first command that saw it, median", 1),
        Field("lag_ms_p95", float, "the same, 95th percentile", 1),
        Field("goal_x", float, "the goal it drives to (map frame); no goal: absent", 2),
        Field("goal_y", float, "", 2),
        Field("no_path", bool, "the planner finds no path to the goal"),
        Field("at_goal", bool, "within the goal tolerance"),
        Field("feedback_points", int, "vetoes fed back into the map"),
        Field("replans", int, "plans made"),
        Field("fresh_searches", int, "searches started afresh"),
        Field("known_cells", int, "map cells with a cost"),
        Field("lethal_cells", int, "map cells that are lethal"),
        Field("chosen_deg", int, "the arbiter's chosen direction; none: absent"),
        Field("all_vetoed", bool, "every direction vetoed"),
    ),
    "eye": _fields(
        Field("pairs_processed", int, "stereo pairs turned into terrain"),
        Field("source", str, "where its pairs come from (sim, or a camera)"),
        Field("mapping", bool, "publishing terrain (false while its clock is over the hard bound)"),
        Field("video_pairs_read", int, "pairs read from the cameras"),
        Field("video_pairs_dropped", int, "pairs the cameras gave while one was processed"),
        Field("cycle_ms_median", float, "a pair's processing time, median of the last 20", 1),
        Field("colour_updates", int, "colour model updates"),
        Field("hazards_known", int, "hazards it has heard of"),
        Field("rig_work_width", int, "the width it processes pairs at (eye.rig)"),
        Field("rig_disparities", int, "the disparity search range"),
        Field("rig_nearest_m", float, "the nearest depth the search covers", 3),
        Field("rig_max_range_m", float, "the terrain's far limit", 2),
        Field("rig_ground_band_m", float, "the ground plane is fitted within this range", 2),
        Field("rig_label_range_m", float, "the colour model learns within this range", 2),
        Field("rig_max_height_m", float, "the height window's top", 2),
        Field("rig_overridden", str, "the settings set by hand, comma-separated, or none"),
        Field("ground_plane", str, "fitted, or nominal (the mount as calibrated: no plane could be fitted)"),
        Field("ground_points", int, "the ground fit's candidate points in the last pair"),
        Field("ground_uncertainty_m", float, "the nominal plane's height error at the far limit (0 when fitted)", 2),
    ),
    "lowlevel": _fields(
        Field("mode", str, "the vehicle's mode (lagr: the status frame's; AgileX: its control mode)"),
        Field("estop", bool, "the emergency stop is pressed"),
        Field("bumper", bool, "the bumper is pressed"),
        Field("vehicle_watchdog_fault", bool, "the vehicle's own watchdog stopped it"),
        Field("watchdog_trips", int, "times the 120 ms command watchdog zeroed the motors"),
        Field("watchdog_active", bool, "the command watchdog holds the motors at zero now"),
        Field("drive_frames_sent", int, "drive frames sent"),
        Field("pose_initialised", bool, "the pose filter has a pose"),
        Field("heading_known", bool, "the pose filter knows the heading"),
        Field("gps_used", int, "GPS fixes fused"),
        Field("gps_rejected", int, "GPS fixes refused as implausible"),
        Field("hazards", str, "hazards detected, kind:count,..."),
        Field("gps_receiver", str, "the NMEA receiver's URL (--gps)"),
        Field("gps_fixes", int, "NMEA fixes read"),
        Field("gps_port_errors", int, "errors reading the receiver's port"),
        Field("bus", str, "the CAN bus, interface:channel"),
        Field("bus_state", str, "python-can's state of the bus"),
        Field("vehicle_state", str, "AgileX: the base's state"),
        Field("battery_v", float, "AgileX: the battery's voltage", 1),
        Field("base_faults", str, "AgileX: the base's named error bits, or none"),
        Field("can_mode_requests", int, "AgileX: CAN mode requests sent"),
        Field("motor_currents_a", str, "AgileX: each motor's current, comma-separated"),
    ),
    "sim": _fields(
        Field("sim_time_s", float, "the simulation's time", 2),
        Field("real_time_factor", float, "sim seconds per wall second, measured", 2),
        Field("collisions", int, "the vehicle's collisions"),
        Field("can_sent", int, "CAN frames the vehicle sent"),
        Field("can_commands", int, "drive commands the vehicle took"),
        Field("watchdog_fault", bool, "the vehicle's watchdog stopped it"),
        Field("lockstep_members", str, "hosts the lock-step waits for, comma-separated"),
        Field("lockstep_dropped", str, "hosts it stopped waiting for, comma-separated"),
    ),
    "ros2": _fields(
        Field("ros_domain_id", int, "the ROS 2 domain"),
        Field("ros_topics", int, "ROS 2 topics published"),
        Field("ros_published", int, "ROS 2 messages published"),
    ),
    "recorder": _fields(
        Field("received", int, "samples received"),
        Field("written", int, "messages written"),
        Field("backlog", int, "samples waiting to be written"),
        Field("keys", int, "keys recorded"),
    ),
    "replay": _fields(
        Field("sent", int, "messages published"),
        Field("left_out", int, "messages not published (filtered)"),
        Field("loops", int, "passes through the recording"),
    ),
    "viewer": _fields(
        Field("forwarded", int, "messages forwarded to Foxglove"),
        Field("channels", int, "Foxglove channels"),
        Field("port", int, "the WebSocket port"),
    ),
    "router": {},
}


class StatusError(ValueError):
    """A status that does not fit its declaration (one line)."""


def role(host: str) -> str:
    """The kind of host a host name is: ``eye`` for ``eye/left``."""
    return host.split("/", 1)[0]


def fields_of(host: str) -> dict[str, Field]:
    """Every field a host of this name may report."""
    return {**FIELDS, **ROLE_FIELDS.get(role(host), {})}


def _text(f: Field, value: Any) -> str:
    if f.kind is bool:
        if not isinstance(value, bool):
            raise StatusError(f"status field {f.name}: {value!r} is not a bool")
        return "true" if value else "false"
    if f.kind is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise StatusError(f"status field {f.name}: {value!r} is not an int")
        return str(value)
    if f.kind is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise StatusError(f"status field {f.name}: {value!r} is not a number")
        return f"{float(value):.{f.digits}f}" if f.digits is not None else repr(float(value))
    if not isinstance(value, str):
        raise StatusError(f"status field {f.name}: {value!r} is not a str")
    return value


def _value(f: Field, text: str) -> Any:
    try:
        if f.kind is bool:
            return {"true": True, "false": False}[text]
        if f.kind is int:
            return int(text)
        if f.kind is float:
            return float(text)
    except (KeyError, ValueError):
        raise StatusError(f"status field {f.name}: {text!r} is not a valid {f.kind.__name__}") from None
    return text


def encode_fields(host: str, values: Mapping[str, Any], own: Iterable[Field] = ()) -> list[tuple[str, str]]:
    """A host's typed field values as the status's key/value strings (a value of None: left out). ``own``: the
    fields a host outside this project declares itself (``Host.status_fields``), which readers here keep as
    text."""
    declared = {**fields_of(host), **{f.name: f for f in own}}
    out = []
    for name, value in values.items():
        if name not in declared:
            raise StatusError(f"status field {name!r} of {host} is not declared (lagr/wire/status.py, or the host's "
                              "status_fields)")
        if value is not None:
            out.append((name, _text(declared[name], value)))
    return out


def encode_counters(counters: Mapping[str, int]) -> list[tuple[str, str]]:
    for name, value in counters.items():
        if isinstance(value, bool) or not isinstance(value, int):
            raise StatusError(f"counter {name!r}: {value!r} is not an int")
    return [(name, str(value)) for name, value in counters.items()]


@dataclass
class HostStatus:
    """One status sample, typed: the host's fields and its counters."""

    host: str
    fields: dict[str, Any] = field(default_factory=dict)
    counters: dict[str, int] = field(default_factory=dict)

    def values(self) -> dict[str, Any]:
        """Fields and counters in one mapping (a counter and a field never share a name)."""
        return {**self.counters, **self.fields}


def decode(statuses: Iterable[tuple[str, Iterable[tuple[str, str]]]]) -> HostStatus:
    """A status array's ``(name, [(key, value), ...])`` entries, typed; StatusError for one that does not fit.
    A field this version does not declare (a newer host's) is kept as text."""
    entries = list(statuses)
    hosts = [name for name, _ in entries if not name.endswith(COUNTERS_SUFFIX)]
    if len(hosts) != 1:
        raise StatusError(f"a status names {len(hosts)} hosts, not one")
    result = HostStatus(hosts[0])
    declared = fields_of(result.host)
    for name, pairs in entries:
        if name == result.host:
            for key, text in pairs:
                result.fields[key] = _value(declared[key], text) if key in declared else text
        elif name == result.host + COUNTERS_SUFFIX:
            for key, text in pairs:
                try:
                    result.counters[key] = int(text)
                except ValueError:
                    raise StatusError(f"counter {key}: {text!r} is not an int") from None
        else:
            raise StatusError(f"a status of {result.host} holds an entry for {name}")
    return result


def from_message(msg: Any) -> HostStatus:
    """A decoded ``DiagnosticArray`` as a :class:`HostStatus`."""
    return decode((st.name, [(kv.key, kv.value) for kv in st.values]) for st in msg.status)
