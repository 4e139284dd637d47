"""CAN protocols as DBC files read with cantools by both sides of the bus, the
simulator's vehicle and the low-level host, plus the checks cantools leaves to
the application: checksum, signal ranges and rolling counters.

:class:`CanDatabase` is one DBC; the module's functions (``encode``,
``decode``, ...) are those of the lagr protocol (``lagr/vehicle/vehicles/lagr.dbc``),
whose constants are here too. The AgileX protocol's are in :mod:`lagr.vehicle.agilex`.

Decoding a frame either returns ``(name, signals)`` or raises
:class:`CanFrameError` whose ``kind`` says what was wrong (``unknown_id``,
``wrong_dlc``, ``checksum``, ``out_of_range``, ``undecodable``), so a host can
drop and count it per kind.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from importlib import resources

import can
import cantools

ENCODER_TICKS_PER_M = 2000.0
COMMAND_TIMEOUT_S = 0.1  # vehicle-side watchdog on DRIVE_CMD (5 frames at 50 Hz)
MODES = {"AUTO": 0, "RC": 1, "STOPPED": 2}
_CHECKSUMMED = {"DRIVE_CMD"}


class CanFrameError(ValueError):
    """A frame that does not fit the DBC; ``kind`` names the problem."""

    def __init__(self, kind: str, message: str) -> None:
        super().__init__(message)
        self.kind = kind


def dbc_path() -> str:
    """The lagr protocol's DBC (other protocols' are named by their vehicle profiles)."""
    return str(resources.files("lagr.vehicle") / "vehicles" / "lagr.dbc")


@dataclass(frozen=True)
class _Layout:
    """What encode and decode need of one DBC message, looked up once: a host handles
    hundreds of frames a second, and every lookup and signal walk is paid on each."""

    message: cantools.database.can.Message
    checksummed: bool
    ranges: tuple[tuple[str, float, float], ...]  # (signal, minimum, maximum) of the bounded signals
    counted: bool  # carries a rolling ``Counter`` signal


class CanDatabase:
    """One DBC's frames: encode and decode with the checks cantools leaves to the application."""

    def __init__(self, path: str, checksummed: frozenset[str] = frozenset()) -> None:
        self.path = path
        db = cantools.database.load_file(path)
        self._by_name = {m.name: _Layout(m, m.name in checksummed,
                                         tuple((sig.name, sig.minimum, sig.maximum) for sig in m.signals
                                               if sig.minimum is not None and sig.maximum is not None),
                                         any(sig.name == "Counter" for sig in m.signals))
                         for m in db.messages}
        self._by_id = {layout.message.frame_id: layout for layout in self._by_name.values()}

    def message_names(self) -> list[str]:
        return list(self._by_name)

    def frame_id(self, name: str) -> int:
        return self._by_name[name].message.frame_id

    def has_counter(self, name: str) -> bool:
        """Does DBC message ``name`` carry a rolling ``Counter``?"""
        return self._by_name[name].counted

    def cycle_time_s(self, name: str) -> float:
        return self._by_name[name].message.cycle_time / 1000.0

    def encode(self, name: str, signals: dict[str, float], timestamp: float = 0.0) -> can.Message:
        """A python-can message for DBC message ``name``; values are clipped to range."""
        layout = self._by_name[name]
        values = {sig.name: signals.get(sig.name, 0) for sig in layout.message.signals}
        for signal, low, high in layout.ranges:
            values[signal] = min(max(values[signal], low), high)
        data = bytearray(layout.message.encode(values, strict=False))
        if layout.checksummed:
            data[7] = _checksum(data)
        return can.Message(arbitration_id=layout.message.frame_id, data=bytes(data), is_extended_id=False,
                           timestamp=timestamp)

    def decode(self, msg: can.Message) -> tuple[str, dict[str, float]]:
        """``(name, signals)`` of a frame; CanFrameError if it does not fit the DBC."""
        layout = self._by_id.get(msg.arbitration_id)
        if layout is None:
            raise CanFrameError("unknown_id", f"unknown CAN id 0x{msg.arbitration_id:X}")
        message = layout.message
        if msg.is_error_frame or msg.is_remote_frame or msg.dlc != message.length or len(msg.data) != message.length:
            raise CanFrameError("wrong_dlc", f"{message.name}: DLC {msg.dlc}, expected {message.length}")
        if layout.checksummed and msg.data[7] != _checksum(msg.data):
            raise CanFrameError("checksum", f"{message.name}: bad checksum")
        try:
            signals = message.decode(bytes(msg.data), decode_choices=False, scaling=True)
        except Exception as exc:  # cantools raises a variety on bad data
            raise CanFrameError("undecodable", f"{message.name}: {exc}") from None
        for signal, low, high in layout.ranges:
            value = signals[signal]
            if not low - 1e-9 <= value <= high + 1e-9:
                raise CanFrameError("out_of_range", f"{message.name}.{signal} = {value} outside [{low}, {high}]")
        return message.name, signals


def _checksum(data: bytes) -> int:
    return sum(data[:7]) & 0xFF


@cache
def load(path: str, checksummed: frozenset[str] = frozenset()) -> CanDatabase:
    """The database of a DBC file, read once per process."""
    return CanDatabase(path, checksummed)


@cache
def database() -> CanDatabase:
    """The lagr protocol's database; its functions below are this database's."""
    return load(dbc_path(), frozenset(_CHECKSUMMED))


def message_names() -> list[str]:
    return database().message_names()


def frame_id(name: str) -> int:
    return database().frame_id(name)


def has_counter(name: str) -> bool:
    return database().has_counter(name)


def cycle_time_s(name: str) -> float:
    return database().cycle_time_s(name)


def encode(name: str, signals: dict[str, float], timestamp: float = 0.0) -> can.Message:
    return database().encode(name, signals, timestamp)


def decode(msg: can.Message) -> tuple[str, dict[str, float]]:
    return database().decode(msg)


class RollingCounter:
    """Tracks a 4-bit rolling counter per message; ``check`` says if a frame follows the stream.

    A frame follows if its counter is one more than the last frame that followed. One that does
    not is rejected, and the stream picks up again at the next frame whose counter is one more than
    the rejected one's: after a lost frame, one more frame is rejected before the stream is back;
    a stray frame with a wrong counter (injected, or replayed from another stream) is rejected
    and leaves the stream as it was, so the next real frame follows.
    """

    def __init__(self, modulo: int = 16) -> None:
        self.modulo = modulo
        self._last: dict[str, int] = {}
        self._rejected: dict[str, int] = {}

    def check(self, name: str, counter: int) -> bool:
        """True if ``counter`` follows the stream for ``name`` (or is its first)."""
        counter = int(counter)
        last = self._last.get(name)
        rejected = self._rejected.pop(name, None)
        if last is None or counter == (last + 1) % self.modulo or \
                (rejected is not None and counter == (rejected + 1) % self.modulo):
            self._last[name] = counter
            return True
        self._rejected[name] = counter
        return False

    def reset(self) -> None:
        self._last.clear()
        self._rejected.clear()


class CounterSource:
    """Produces the next rolling counter value per message name."""

    def __init__(self, modulo: int = 16) -> None:
        self.modulo = modulo
        self._next: dict[str, int] = {}

    def next(self, name: str) -> int:
        value = self._next.get(name, 0)
        self._next[name] = (value + 1) % self.modulo
        return value
