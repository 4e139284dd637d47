"""The low-level host's CAN bus, from python-can's own configuration rules.

``--can-interface``, ``--can-channel`` and ``--can-bitrate`` win; otherwise
python-can's environment (``CAN_INTERFACE``, ``CAN_CHANNEL``,
``CAN_BITRATE``) and config files (``~/can.conf``, ``./can.conf``, with
``--can-context`` choosing a section) apply; with none of them, the
project's virtual bus (``interface=zenoh, channel=vehicle``) on the host's
own Zenoh session, so CAN frames keep their order with the host's other
traffic. A real robot: ``--can-interface socketcan --can-channel can0``.
"""

from __future__ import annotations

import argparse

import can
import can.util

from lagr.hosting.argtypes import positive_int

DEFAULT_INTERFACE = "zenoh"
DEFAULT_CHANNEL = "vehicle"


def add_bus_arguments(parser: argparse.ArgumentParser) -> None:
    group = parser.add_argument_group("CAN bus (python-can)")
    group.add_argument("--can-interface", metavar="NAME", help="python-can interface, e.g. socketcan (default zenoh)")
    group.add_argument("--can-channel", metavar="NAME", help="channel, e.g. can0 (default vehicle)")
    group.add_argument("--can-bitrate", type=positive_int, metavar="BPS",
                       help="bitrate, e.g. 500000 (default: the vehicle profile's, where the interface sets one)")
    group.add_argument("--can-context", metavar="SECTION", help="section of a python-can config file")


def bus_config(args: argparse.Namespace) -> dict:
    """The effective python-can configuration (explicit, env, files, then our default)."""
    explicit = {k: v for k, v in (("interface", args.can_interface), ("channel", args.can_channel),
                                  ("bitrate", args.can_bitrate)) if v is not None}
    configured = dict(can.util.load_file_config(section=args.can_context or "default"))
    configured.update(can.util.load_environment_config(context=args.can_context))
    configured.update(explicit)
    if not configured.get("interface"):
        explicit = {"interface": DEFAULT_INTERFACE, "channel": DEFAULT_CHANNEL, **explicit}
    try:
        config = can.util.load_config(config=explicit, context=args.can_context)
    except (can.CanError, ValueError) as exc:
        wanted = f"{configured.get('interface', '?')}:{configured.get('channel') or DEFAULT_CHANNEL}"
        raise can.CanInitializationError(f"cannot open CAN bus {wanted}: {exc}") from None
    if config.get("channel") is None:
        config["channel"] = DEFAULT_CHANNEL
    return config


def open_bus(args: argparse.Namespace, session=None, ns: str | None = None) -> can.BusABC:
    config = bus_config(args)
    vehicle = getattr(args, "vehicle", None)
    if vehicle is not None and config["interface"] != "zenoh":
        config.setdefault("bitrate", vehicle.bitrate)  # an interface that sets the bus's rate sets the base's
    # the host reads its frames once per cycle (drain): let them wait in Zenoh, no Python per sample
    extra = {"session": session, "ns": ns, "polled": True} if config["interface"] == "zenoh" else {}
    try:
        return can.Bus(**{**config, **extra})  # the host's own session, namespace and polling win
    except (can.CanError, ValueError, OSError, ImportError) as exc:
        raise can.CanInitializationError(
            f"cannot open CAN bus {config['interface']}:{config['channel']}: {exc}"
        ) from None
