"""mTLS and the access-control list, against a real router and real hosts.

``lagr certs`` makes the CA, the host certificates and the secure configs;
the router runs with its secure config; hosts and test sessions connect with
theirs.
"""

from __future__ import annotations

import json
import subprocess
import threading
from pathlib import Path

import json5
import pytest

from deploy.processes import READY_MARK, Child, python_module
from deploy.security import IDENTITIES, SHIPPED_CERT_DIR, secure_config
from lagr.hosting.netutil import free_port
from lagr.hosting.session import RouterUnreachable, SessionOptions, open_session, wait_for_subscribers
from lagr.wire import messages
from lagr.wire.keys import Keys
from tests.helpers.status import status_values

ROOT = Path(__file__).resolve().parents[1]
KEYS = Keys()


@pytest.fixture(scope="module")
def pki(tmp_path_factory) -> Path:
    out = tmp_path_factory.mktemp("tls")
    result = subprocess.run(["lagr", "certs", str(out)], capture_output=True, text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    return out


@pytest.fixture
def secure_router(pki):
    endpoint = f"tls/127.0.0.1:{free_port()}"
    child = Child(python_module("deploy.router", "--zenoh-config", str(pki / "zenoh" / "router.json5"),
                                "--listen", endpoint), name="router")
    child.wait_for_line(READY_MARK, 20)
    yield endpoint
    child.stop()


def session_as(pki: Path, identity: str, endpoint: str, config: dict | None = None):
    path = pki / "zenoh" / f"{identity}.json5"
    if config is not None:
        path = pki / f"custom-{identity}.json5"
        path.write_text(json.dumps(config))
    return open_session(SessionOptions(config_file=path, connect=[endpoint], connect_timeout_s=4.0), "client")


@pytest.mark.scenario
def test_certs_have_one_identity_per_host_and_keys_are_private(pki):
    for identity in IDENTITIES:
        assert (pki / f"{identity}.pem").exists()
        assert (pki / f"{identity}.key").stat().st_mode & 0o077 == 0
    router = json5.loads((pki / "zenoh" / "router.json5").read_text())
    assert router["transport"]["link"]["tls"]["enable_mtls"] is True
    assert router["access_control"]["default_permission"] == "deny"
    assert router["scouting"]["multicast"]["enabled"] is False


@pytest.mark.scenario
def test_a_client_with_no_certificate_cannot_connect(pki, secure_router):
    # It trusts the CA, so the only thing missing is its own certificate.
    no_cert = {"mode": "client", "scouting": {"multicast": {"enabled": False}},
               "transport": {"link": {"tls": {"root_ca_certificate": str(pki / "ca.pem")}}}}
    with pytest.raises(RouterUnreachable):
        session_as(pki, "nobody", secure_router, no_cert)
    # ...while the same router takes a client that shows one.
    session_as(pki, "tools", secure_router).close()


@pytest.mark.scenario
def test_a_certificate_from_another_ca_is_refused(pki, secure_router, tmp_path):
    subprocess.run(["lagr", "certs", str(tmp_path / "other")], check=True, capture_output=True, timeout=60)
    stranger = secure_config("planner", str(tmp_path / "other"))
    stranger["transport"]["link"]["tls"]["root_ca_certificate"] = str(pki / "ca.pem")
    with pytest.raises(RouterUnreachable):
        session_as(pki, "stranger", secure_router, stranger)


@pytest.mark.scenario
def test_an_eye_certificate_cannot_command_the_low_level_host_but_the_planner_can(pki, secure_router):
    lowlevel = Child(python_module("lowlevel", "--zenoh-config", str(pki / "zenoh" / "lowlevel.json5"),
                                   "--connect", secure_router), name="lowlevel")
    tools = session_as(pki, "tools", secure_router)
    eye = session_as(pki, "eye-left", secure_router)
    planner = session_as(pki, "planner", secure_router)
    statuses: list[dict] = []
    seen = threading.Condition()

    def on_status(sample) -> None:
        with seen:
            statuses.append(status_values(sample))
            seen.notify_all()

    def next_status() -> dict:
        with seen:
            n = len(statuses)
            assert seen.wait_for(lambda: len(statuses) > n, timeout=10), "no status from the low-level host"
            return statuses[-1]

    sub = tools.declare_subscriber(KEYS.status("lowlevel"), on_status)
    try:
        lowlevel.wait_for_line("started", 30)
        command = messages.default("geometry_msgs/msg/TwistStamped")
        command.twist.linear.x = 0.3
        payload = messages.encode(command)
        encoding = messages.encoding_for("geometry_msgs/msg/TwistStamped")
        eye_pub = eye.declare_publisher(KEYS.cmd(), encoding=encoding)
        # The router tells a denied publisher nothing; give its puts every chance to get through.
        wait_for_subscribers(eye_pub, timeout_s=3.0)
        for _ in range(20):
            eye_pub.put(payload)
        next_status()
        assert next_status().get("commands", "0") == "0", "an eye's motor commands reached the low-level host"
        planner_pub = planner.declare_publisher(KEYS.cmd(), encoding=encoding)
        assert wait_for_subscribers(planner_pub, timeout_s=10.0)
        for _ in range(20):
            planner_pub.put(payload)
        next_status()
        assert int(next_status().get("commands", "0")) == 20, "the planner's commands get through"
    finally:
        sub.undeclare()
        for s in (tools, eye, planner):
            s.close()
        lowlevel.stop()


@pytest.mark.scenario
def test_each_host_may_publish_only_under_its_own_keys(pki, secure_router):
    listener = session_as(pki, "tools", secure_router)
    got: list[tuple[str, str]] = []  # (key, who sent it: the payload)
    done = threading.Event()
    sub = listener.declare_subscriber(f"{KEYS.ns}/**", lambda s: (
        got.append((str(s.key_expr), s.payload.to_bytes().decode())), str(s.key_expr).endswith("end") and done.set()))
    attempts = {  # identity -> (allowed key, forbidden key)
        "eye-left": (KEYS.terrain("left"), KEYS.odom()),
        "lowlevel": (KEYS.hazard(), KEYS.clock()),
        "sim": (KEYS.clock(), KEYS.cmd()),
        "planner": (KEYS.cmd(), KEYS.stereo("left")),
        "tools": (KEYS.goal(), KEYS.hazard()),
    }
    try:
        for identity, (allowed, forbidden) in attempts.items():
            s = session_as(pki, identity, secure_router)
            pub = s.declare_publisher(allowed)
            assert wait_for_subscribers(pub, timeout_s=10.0)
            s.put(forbidden, identity)
            pub.put(identity)
            s.close()
        end = session_as(pki, "tools", secure_router)
        end.put(f"{KEYS.ns}/bench/end", b"")
        assert done.wait(10)
        end.close()
        for identity, (allowed, forbidden) in attempts.items():
            assert (allowed, identity) in got, f"{identity} could not publish on its own key {allowed}"
            assert (forbidden, identity) not in got, f"{identity} published on {forbidden}"
    finally:
        sub.undeclare()
        listener.close()


def test_shipped_secure_configs_are_what_lagr_certs_generates():
    for identity in IDENTITIES:
        shipped = json5.loads((ROOT / "deploy" / "zenoh" / "secure" / f"{identity}.json5").read_text())
        assert shipped == secure_config(identity, SHIPPED_CERT_DIR), f"{identity}.json5 is stale"


@pytest.mark.scenario
@pytest.mark.timeout(400)
def test_the_mission_runs_end_to_end_under_the_secure_configs(tmp_path):
    result = subprocess.run(["lagr", "up", "--world", "open_field", "--secure", "--router", "auto",
                             "--out", str(tmp_path), "--timeout", "150", "--quiet"],
                            capture_output=True, text=True, timeout=380)
    assert result.returncode == 0, result.stdout[-4000:] + result.stderr[-2000:]
    assert json.loads((tmp_path / "summary.json").read_text())["outcome"] == "goal"
    router = json5.loads((tmp_path / "tls" / "zenoh" / "router.json5").read_text())
    assert router["listen"]["endpoints"][0].startswith("tls/127.0.0.1:")
    assert router["access_control"]["enabled"] is True
