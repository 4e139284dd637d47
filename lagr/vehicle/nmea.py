"""NMEA 0183 GPS sentences, with pynmea2: what a receiver on a serial port says, read and written.

:class:`NmeaReader` takes the bytes a receiver sends (in any chunks), checks
each sentence's checksum and turns GGA (position, fix quality, satellites,
HDOP, altitude), RMC (position and validity) and VTG (speed and course over
ground) into :class:`Fix` es; a sentence that does not parse or whose
checksum is wrong is dropped and counted by kind. ``gga`` and ``rmc`` write
the sentences, for the simulator's receiver.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass

import pynmea2

MAX_LINE = 256  # NMEA's own limit is 82 characters; a longer run without a newline is noise


@dataclass(frozen=True)
class Fix:
    latitude: float
    longitude: float
    altitude_m: float
    quality: int  # GGA's: 0 no fix, 1 GPS, 2 DGPS, 4 RTK fixed, 5 RTK float
    satellites: int
    hdop: float
    speed_mps: float | None = None  # from the latest VTG or RMC
    course_deg: float | None = None


class NmeaReader:
    """Bytes from a GPS receiver in, fixes out; malformed sentences counted in ``errors``."""

    def __init__(self) -> None:
        self._buffer = b""
        self.errors: Counter[str] = Counter()
        self.sentences: Counter[str] = Counter()
        self._speed: float | None = None
        self._course: float | None = None

    def feed(self, data: bytes) -> list[Fix]:
        self._buffer += data
        *lines, self._buffer = self._buffer.split(b"\n")
        if len(self._buffer) > MAX_LINE:
            self.errors["overlong"] += 1
            self._buffer = b""
        fixes = []
        for raw in lines:
            fix = self._sentence(raw.strip())
            if fix is not None:
                fixes.append(fix)
        return fixes

    def _sentence(self, raw: bytes) -> Fix | None:
        if not raw:
            return None
        try:
            msg = pynmea2.parse(raw.decode("ascii"), check=True)
        except pynmea2.ChecksumError:
            self.errors["checksum"] += 1
            return None
        except (pynmea2.ParseError, UnicodeDecodeError, ValueError, AttributeError):
            self.errors["unparsable"] += 1
            return None
        kind = getattr(msg, "sentence_type", "")
        self.sentences[kind] += 1
        try:
            if kind == "VTG":
                self._speed = None if msg.spd_over_grnd_kmph is None else float(msg.spd_over_grnd_kmph) / 3.6
                self._course = None if msg.true_track is None else float(msg.true_track)
            elif kind == "RMC" and msg.status == "A" and msg.spd_over_grnd is not None:
                self._speed = float(msg.spd_over_grnd) * 0.514444  # knots
            elif kind == "GGA":
                return self._gga(msg)
        except (TypeError, ValueError):
            self.errors["bad_field"] += 1
        return None

    def _gga(self, msg) -> Fix | None:
        quality = int(msg.gps_qual or 0)
        if quality == 0:
            self.errors["no_fix"] += 1
            return None
        lat, lon = float(msg.latitude), float(msg.longitude)
        if not (math.isfinite(lat) and math.isfinite(lon) and -90 <= lat <= 90 and -180 <= lon <= 180):
            self.errors["bad_field"] += 1
            return None
        altitude = float(msg.altitude) if msg.altitude not in (None, "") else 0.0
        return Fix(lat, lon, altitude, quality, int(msg.num_sats or 0), float(msg.horizontal_dil or 0.0),
                   self._speed, self._course)


def _dm(value: float, hemispheres: str, degree_digits: int) -> tuple[str, str]:
    """Degrees as NMEA's (d)ddmm.mmmmm and its hemisphere letter."""
    hemisphere = hemispheres[0] if value >= 0 else hemispheres[1]
    value = abs(value)
    degrees = int(value)
    minutes = (value - degrees) * 60.0
    return f"{degrees:0{degree_digits}d}{minutes:08.5f}", hemisphere


def _time(t: float) -> str:
    seconds = t % 86400.0
    return f"{int(seconds // 3600):02d}{int(seconds % 3600 // 60):02d}{seconds % 60:05.2f}"


def gga(t: float, lat: float, lon: float, altitude_m: float, satellites: int, hdop: float, quality: int = 1) -> str:
    """A GGA sentence (with its checksum) for a fix at ``t`` seconds into the day."""
    la, ns = _dm(lat, "NS", 2)
    lo, ew = _dm(lon, "EW", 3)
    fields = (_time(t), la, ns, lo, ew, str(quality), f"{satellites:02d}", f"{hdop:.1f}", f"{altitude_m:.1f}", "M",
              "0.0", "M", "", "")
    return str(pynmea2.GGA("GP", "GGA", fields))


def rmc(t: float, lat: float, lon: float, speed_mps: float, course_deg: float) -> str:
    """An RMC sentence (valid) for a fix at ``t`` seconds into the day (date fixed: a simulation's)."""
    la, ns = _dm(lat, "NS", 2)
    lo, ew = _dm(lon, "EW", 3)
    fields = (_time(t), "A", la, ns, lo, ew, f"{speed_mps / 0.514444:.2f}", f"{course_deg % 360:.1f}", "010126",
              "", "", "A")
    return str(pynmea2.RMC("GP", "RMC", fields))


def vtg(speed_mps: float, course_deg: float) -> str:
    """A VTG sentence: course (true, degrees) and speed over ground."""
    fields = (f"{course_deg % 360:.1f}", "T", "", "M", f"{abs(speed_mps) / 0.514444:.2f}", "N",
              f"{abs(speed_mps) * 3.6:.2f}", "K", "A")
    return str(pynmea2.VTG("GP", "VTG", fields))
