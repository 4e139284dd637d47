"""The simulator's GPS receiver as a real one is wired: NMEA 0183 sentences on a TCP port.

``python -m sim_bridge --nmea-port 10110`` serves, on 127.0.0.1, the GGA, RMC
and VTG sentences of every GPS fix (5 Hz of sim time, with the receiver's
noise of :mod:`sim_bridge.sensors`) to every client that connects, so
``python -m lowlevel --gps socket://127.0.0.1:10110`` reads it through
pyserial as it reads a receiver on ``/dev/ttyACM0``. A client that stops
reading is dropped; the simulator never waits for one.
"""

from __future__ import annotations

import logging
import math
import socket
import threading

from lagr.hosting.netutil import LOOPBACK
from lagr.vehicle import nmea

log = logging.getLogger("sim")
FIX_PERIOD_S = 0.2


class NmeaServer:
    def __init__(self, port: int, host: str = LOOPBACK) -> None:
        self.listener = socket.create_server((host, port))
        self.port = self.listener.getsockname()[1]
        self.clients: list[socket.socket] = []
        self.lock = threading.Lock()
        self.sent = 0
        self.next_fix = 0.0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._accept, name="nmea-accept", daemon=True)
        self._thread.start()

    def _accept(self) -> None:
        self.listener.settimeout(0.2)
        while not self._stop.is_set():
            try:
                client, address = self.listener.accept()
            except TimeoutError:
                continue
            except OSError:
                return
            client.setblocking(False)
            with self.lock:
                self.clients.append(client)
            log.info("NMEA client %s:%d connected", *address[:2])

    def due(self, t: float) -> bool:
        return t + 1e-9 >= self.next_fix

    def send_fix(self, t: float, lat: float, lon: float, altitude_m: float, satellites: int, hdop: float,
                 speed_mps: float, yaw: float) -> None:
        """The sentences of one fix at sim time ``t`` (``yaw`` the heading, map frame: 0 east, ccw)."""
        self.next_fix = max(self.next_fix + FIX_PERIOD_S, t + FIX_PERIOD_S / 2)
        course = (90.0 - math.degrees(yaw)) % 360.0  # true course: 0 north, clockwise
        data = "".join(sentence + "\r\n" for sentence in (
            nmea.gga(t, lat, lon, altitude_m, satellites, hdop), nmea.rmc(t, lat, lon, speed_mps, course),
            nmea.vtg(speed_mps, course))).encode()
        with self.lock:
            for client in list(self.clients):
                try:
                    client.sendall(data)
                except (BlockingIOError, OSError):  # not reading, or gone: never wait for it
                    self.clients.remove(client)
                    client.close()
        self.sent += 1

    def close(self) -> None:
        self._stop.set()
        self.listener.close()
        with self.lock:
            for client in self.clients:
                client.close()
            self.clients.clear()
