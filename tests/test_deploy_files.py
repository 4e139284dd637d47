"""The shipped deployment files say only what the hosts understand.

Docker cannot run here, so the compose file and the systemd units are read
and every command in them is parsed by the real host's own argument parser
(and the host object built from it), and every Zenoh config they name is
loaded the way the host would load it.
"""

from __future__ import annotations

import configparser
import re
import shlex
from pathlib import Path

import pytest
import yaml

from deploy.router import Router
from eye.host import Eye
from lagr.hosting.session import SessionOptions, build_config_dict, zenoh_config
from lowlevel.host import LowLevel
from planner_host.host import PlannerHost
from sim_bridge.host import SimBridge

ROOT = Path(__file__).resolve().parents[1]
HOSTS = {"sim_bridge": SimBridge, "lowlevel": LowLevel, "eye": Eye, "planner_host": PlannerHost}
CONFIG_DIRS = ("/app/deploy/zenoh/", "/etc/lagr/zenoh/")


def host_for(argv: list[str]):
    """The host class and its arguments for a shipped command line."""
    if Path(argv[0]).name == "lagr":
        assert argv[1] == "router", f"unknown lagr subcommand in {argv}"
        return Router, argv[2:]
    assert Path(argv[0]).name.startswith("python") and argv[1] == "-m", f"not a host command: {argv}"
    assert argv[2] in HOSTS, f"no host module {argv[2]!r}"
    return HOSTS[argv[2]], argv[3:]


def check_command(argv: list[str]) -> None:
    cls, args = host_for(argv)
    parser = cls.build_parser()
    parsed = parser.parse_args(args)  # exits (SystemExit) on an option the host does not have
    cls(parsed)
    if parsed.zenoh_config:
        name = parsed.zenoh_config
        for prefix in CONFIG_DIRS:
            name = name.removeprefix(prefix)
        local = ROOT / "deploy" / "zenoh" / name
        assert local.exists(), f"{parsed.zenoh_config} is not a shipped config"
        options = SessionOptions(config_file=local, mode=parsed.mode, connect=parsed.connect or [],
                                 listen=parsed.listen or [])
        zenoh_config(build_config_dict(options, cls.default_mode), options)


def compose_services() -> dict:
    return yaml.safe_load((ROOT / "deploy" / "compose.yaml").read_text())["services"]


def test_compose_has_one_service_per_lagr_computer_plus_sim_and_router():
    assert set(compose_services()) == {"router", "sim", "lowlevel", "eye-left", "eye-right", "planner"}


@pytest.mark.parametrize("service", sorted(compose_services()))
def test_compose_service_command_is_a_real_host_command(service):
    spec = compose_services()[service]
    assert spec["image"] == "lagr"
    check_command(spec["command"])
    if service != "router":
        assert "tcp/router:7447" in spec["command"], "hosts find the router by its service name"


def test_dockerfile_installs_the_project_and_every_package_it_copies_exists():
    text = (ROOT / "Dockerfile").read_text()
    assert "pip install" in text
    for src in re.findall(r"^COPY (\S+) ", text, re.M):
        assert (ROOT / src).exists(), f"Dockerfile copies {src}, which does not exist"


def systemd_env() -> dict[str, str]:
    lines = (ROOT / "deploy" / "systemd" / "lagr.env").read_text().splitlines()
    return dict(line.split("=", 1) for line in lines if line.strip() and not line.startswith("#"))


@pytest.mark.parametrize("unit", sorted(p.name for p in (ROOT / "deploy" / "systemd").glob("*.service")))
def test_systemd_unit_starts_a_real_host_command(unit):
    parser = configparser.ConfigParser(interpolation=None, strict=False)
    parser.optionxform = str
    parser.read(ROOT / "deploy" / "systemd" / unit)
    assert parser["Service"]["EnvironmentFile"] == "/etc/lagr/lagr.env"
    assert parser["Service"]["Restart"] == "on-failure"
    env = systemd_env()
    exec_start = re.sub(r"\$\{(\w+)\}", lambda m: env[m.group(1)], parser["Service"]["ExecStart"])
    for instance in (["left", "right"] if "@" in unit else [""]):
        check_command(shlex.split(exec_start.replace("%i", instance)))
    if "--rt-priority" in exec_start and parser["Service"].get("User", "root") != "root":
        # a user's host asking for SCHED_FIFO without the capability stops at start
        assert "CAP_SYS_NICE" in parser["Service"].get("AmbientCapabilities", "")
    if "--cpu-latency-us" in exec_start and parser["Service"].get("User", "root") != "root":
        # a user's host asking for a CPU latency without write access to the device stops at start
        assert _udev_grants_cpu_latency_to(parser["Service"]["User"])


def _udev_grants_cpu_latency_to(group: str) -> bool:
    for path in (ROOT / "deploy" / "udev").glob("*.rules"):
        for line in path.read_text().splitlines():
            if line.startswith("#") or 'KERNEL=="cpu_dma_latency"' not in line:
                continue
            fields = dict(re.findall(r'(\w+)=+"([^"]*)"', line))
            if fields.get("GROUP") == group and int(fields.get("MODE", "0"), 8) & 0o020:
                return True
    return False
