"""docs/cli.md is the commands' own --help, regenerated: it is current, and it covers every command."""

from __future__ import annotations

from deploy.cli import SUBCOMMANDS
from tools import cli_reference


def test_the_cli_reference_is_current():
    assert cli_reference.PAGE.read_text() == cli_reference.page(), \
        "docs/cli.md is not current: run python3 -m tools.cli_reference"


def test_the_cli_reference_covers_every_command_and_host():
    text = cli_reference.PAGE.read_text()
    for name in SUBCOMMANDS:
        assert f"\n## lagr {name}\n" in text
    for host in ("sim_bridge", "lowlevel", "eye", "planner_host"):
        assert f"\n## python -m {host}\n" in text and f"usage: python -m {host}" in text
    for mode in ("planner-only", "reactive-only", "planner-reactive", "feedback", "pessimistic"):
        assert mode in text.split("## lagr up\n")[1].split("## lagr view")[0], "lagr up --help lists the modes"


def test_lagr_version_is_the_project_s(capsys):
    import tomllib
    from pathlib import Path

    import pytest

    from deploy.cli import main

    project = tomllib.loads((Path(__file__).resolve().parents[1] / "pyproject.toml").read_text())["project"]
    with pytest.raises(SystemExit) as stopped:
        main(["--version"])
    assert stopped.value.code == 0 and capsys.readouterr().out.strip() == f"lagr {project['version']}"
