"""A GPS receiver on a serial port (or any pyserial URL), read without blocking, its fixes to the pose filter.

``python -m lowlevel --gps /dev/ttyACM0`` (or ``--gps socket://host:port``,
``--gps rfc2217://…``: whatever ``serial.serial_for_url`` opens) reads the
receiver's NMEA 0183 (``lagr.vehicle.nmea``: GGA, RMC, VTG, checksums checked) once
per poll and hands each fix to the low-level core as the vehicle's CAN GPS
would be. A port that fails is closed, counted and opened again a second
later; the host never stops for it.
"""

from __future__ import annotations

import logging
from collections.abc import Callable

import serial

from lagr.vehicle.nmea import Fix, NmeaReader

log = logging.getLogger("lowlevel")
REOPEN_S = 1.0


class GpsOpenError(RuntimeError):
    """The receiver's port cannot be opened at start; the message names it."""


class SerialGps:
    def __init__(self, url: str, baudrate: int, on_fix: Callable[[Fix], None]) -> None:
        self.url, self.baudrate, self.on_fix = url, baudrate, on_fix
        self.reader = NmeaReader()
        self.fixes = 0
        self.port_errors = 0
        self._closed_at: float | None = None
        try:
            self.port = self._open()
        except (serial.SerialException, OSError, ValueError) as exc:
            raise GpsOpenError(f"cannot open the GPS receiver at {url}: {exc}") from None

    def _open(self) -> serial.SerialBase:
        return serial.serial_for_url(self.url, baudrate=self.baudrate, timeout=0)

    def poll(self, now: float) -> None:
        """Read what the receiver sent since the last poll and pass on its fixes."""
        if self.port is None:
            if self._closed_at is not None and now - self._closed_at < REOPEN_S:
                return
            try:
                self.port = self._open()
                log.info("GPS receiver at %s open again", self.url)
            except (serial.SerialException, OSError, ValueError):
                self._closed_at = now
                return
        try:
            data = self.port.read(4096)
        except (serial.SerialException, OSError) as exc:
            self.port_errors += 1
            log.warning("GPS receiver at %s failed (%s); opening it again", self.url, exc)
            self._close(now)
            return
        for fix in self.reader.feed(data):
            self.fixes += 1
            self.on_fix(fix)

    def _close(self, now: float) -> None:
        try:
            self.port.close()
        except (serial.SerialException, OSError):
            pass
        self.port, self._closed_at = None, now

    def close(self) -> None:
        if self.port is not None:
            self._close(0.0)

    def status(self) -> dict[str, object]:
        return {"gps_receiver": self.url, "gps_fixes": int(self.fixes), "gps_port_errors": int(self.port_errors)}

    def status_counters(self) -> dict[str, int]:
        """The NMEA sentences refused, by kind."""
        return {f"gps_nmea_{k}": int(v) for k, v in sorted(self.reader.errors.items())}
