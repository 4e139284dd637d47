"""GPS by NMEA 0183: sentences read and written with pynmea2, a receiver read through pyserial's
``socket://`` URL from the simulator's TCP server, and, end to end, the low-level host fixing its pose
from the simulator's receiver."""

from __future__ import annotations

import socket
import threading
import time

import pytest

from deploy.processes import Child, python_module
from lagr.vehicle.nmea import NmeaReader, gga, rmc, vtg
from lowlevel.gps_serial import GpsOpenError, SerialGps
from sim_bridge.nmea_server import NmeaServer
from tests.helpers.status import running_with_status


def test_written_sentences_read_back_to_the_same_fix_in_any_chunks():
    text = "".join(s + "\r\n" for s in (vtg(1.0, 45.0), rmc(3600.0, -33.8688, 151.2093, 1.0, 45.0),
                                        gga(3600.0, -33.8688, 151.2093, 58.0, 11, 0.9)))
    reader = NmeaReader()
    fixes = [f for i in range(0, len(text), 7) for f in reader.feed(text[i:i + 7].encode())]
    assert len(fixes) == 1 and reader.errors == {}
    fix = fixes[0]
    assert (fix.latitude, fix.longitude) == pytest.approx((-33.8688, 151.2093), abs=1e-6)
    assert (fix.altitude_m, fix.satellites, fix.hdop, fix.quality) == (58.0, 11, 0.9, 1)
    assert fix.speed_mps == pytest.approx(1.0, abs=0.01) and fix.course_deg == pytest.approx(45.0)


def test_a_public_receiver_s_sentence_reads_as_its_documentation_says():
    # the GGA example of the NMEA 0183 reference most receivers' manuals quote
    fix = NmeaReader().feed(b"$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47\r\n")[0]
    assert (fix.latitude, fix.longitude) == pytest.approx((48.1173, 11.516667), abs=1e-6)
    assert (fix.satellites, fix.hdop, fix.altitude_m) == (8, 0.9, 545.4)


def test_bad_sentences_are_dropped_and_counted_by_kind():
    good = gga(10.0, 1.0, 2.0, 3.0, 7, 1.2)
    reader = NmeaReader()
    fixes = reader.feed((good[:-2] + "00\r\n" + "$GPGGA,nonsense\r\n" + "\xff\xfe garbage\r\n"
                         + gga(10.0, 1.0, 2.0, 3.0, 0, 1.2, quality=0) + "\r\n" + "x" * 300).encode("latin-1"))
    assert fixes == []
    # a sentence without its checksum is refused as one with a wrong one: the check is strict
    assert reader.errors == {"checksum": 2, "unparsable": 1, "no_fix": 1, "overlong": 1}
    assert len(reader.feed((good + "\r\n").encode())) == 1, "and the next good one is read"


def _wait_for(condition, poll, timeout_s: float = 10.0) -> bool:
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        poll()
        if condition():
            return True
        time.sleep(0.01)  # the socket has no event to wait on from here; poll it as the host does
    return False


def test_the_receiver_is_read_through_pyserial_from_the_simulator_s_server():
    server = NmeaServer(0)
    fixes = []
    gps = SerialGps(f"socket://127.0.0.1:{server.port}", 9600, fixes.append)
    try:
        assert _wait_for(lambda: server.clients, lambda: None), "the client connected"
        for i in range(5):
            server.send_fix(i * 0.2, 33.7756 + i * 1e-5, -84.3963, 290.0, 9, 1.1, 0.5, 0.0)
        assert _wait_for(lambda: len(fixes) == 5, lambda: gps.poll(time.monotonic()))
        assert fixes[-1].latitude == pytest.approx(33.7756 + 4e-5, abs=1e-7)
        assert fixes[-1].course_deg == pytest.approx(90.0), "heading east is a course of 90 degrees"
        assert gps.status()["gps_fixes"] == 5
    finally:
        gps.close()
        server.close()


def test_a_receiver_that_cannot_be_opened_is_one_line():
    with pytest.raises(GpsOpenError, match=r"cannot open the GPS receiver at /dev/ttyNONE0: "):
        SerialGps("/dev/ttyNONE0", 9600, print)


def test_a_silent_client_is_dropped_and_the_server_never_waits():
    server = NmeaServer(0)
    client = socket.create_connection(("127.0.0.1", server.port))
    client.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 1024)
    try:
        assert _wait_for(lambda: server.clients, lambda: None)
        server.clients[0].setsockopt(socket.SOL_SOCKET, socket.SO_SNDBUF, 4096)  # fill up soon
        started = time.monotonic()
        for i in range(20000):  # never read: its buffers fill and the server lets it go
            server.send_fix(i * 0.2, 1.0, 2.0, 3.0, 9, 1.0, 0.0, 0.0)
            if not server.clients:
                break
        assert not server.clients and time.monotonic() - started < 5.0
    finally:
        client.close()
        server.close()


@pytest.mark.scenario
@pytest.mark.timeout(120)
def test_the_low_level_host_fixes_its_pose_from_the_simulator_s_nmea_receiver(router, client):
    """An AgileX base has no GPS of its own: the host's receiver is the simulator's, by NMEA over TCP."""
    server_port = socket.socket()
    server_port.bind(("127.0.0.1", 0))
    port = server_port.getsockname()[1]
    server_port.close()
    sim = Child(python_module("sim_bridge", "--connect", router, "--vehicle", "agilex_scout2", "--no-cameras",
                              "--nmea-port", str(port), "--rtf", "2"), name="sim")
    try:
        sim.wait_for_line("GPS as NMEA 0183 on tcp 127.0.0.1", 60)
        got = threading.Event()
        with running_with_status(client(), router, "lowlevel", "lowlevel", "--vehicle", "agilex_scout2", "--clock",
                                 "sim", "--datum", "33.7756,-84.3963", "--gps", f"socket://127.0.0.1:{port}",
                                 timeout_s=60) as (_, status):
            deadline = time.monotonic() + 30
            while time.monotonic() < deadline and not got.is_set():
                got.wait(0.2) if status.get("gps_used", 0) < 3 else got.set()
            assert status.get("gps_fixes", 0) >= 3, status
            assert status["gps_used"] >= 3 and status.get("pose_initialised") is True, status
            assert status["mode"] == "can", "and the base took CAN mode from the host"
    finally:
        sim.stop()
