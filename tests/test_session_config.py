"""Zenoh configs: shipped files parse, multicast is never on, errors are clear."""

from __future__ import annotations

import pathlib
import re

import json5
import pytest
import zenoh

from deploy.configs import HOST_CONFIGS, config_dir
from lagr.hosting.session import (
    LOSSLESS_PUBLICATION,
    RouterUnreachable,
    SessionConfigError,
    SessionOptions,
    build_config_dict,
    open_session,
    zenoh_config,
)

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _config(options: SessionOptions) -> zenoh.Config:
    return zenoh_config(build_config_dict(options), options)


def all_json5_files():
    return sorted(p for p in ROOT.rglob("*.json5") if ".venv" not in p.parts)


def test_every_shipped_host_has_a_config():
    for host, filename in HOST_CONFIGS.items():
        assert (config_dir() / filename).is_file(), host


@pytest.mark.parametrize("path", all_json5_files(), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_config_enables_multicast(path):
    data = json5.loads(path.read_text())
    assert data["scouting"]["multicast"]["enabled"] is False, "multicast scouting must be disabled explicitly"
    text = path.read_text()
    assert re.search(r"\"?multicast\"?\s*:\s*\{[^}]*\"?enabled\"?\s*:\s*false", text, re.S)


@pytest.mark.parametrize("path", all_json5_files(), ids=lambda p: p.name)
def test_zenoh_accepts_every_shipped_config(path):
    config = _config(SessionOptions(config_file=path))
    assert json5.loads(config.get_json("scouting/multicast/enabled")) is False


def test_multicast_is_forced_off_whatever_the_file_says(tmp_path):
    path = tmp_path / "bad.json5"
    path.write_text("{mode: 'peer', scouting: {multicast: {enabled: true}}}")
    data = build_config_dict(SessionOptions(config_file=path))
    assert data["scouting"]["multicast"]["enabled"] is False
    assert data["mode"] == "peer"


def test_overrides_win_over_the_file(tmp_path):
    path = tmp_path / "c.json5"
    path.write_text("{mode: 'client', connect: {endpoints: ['tcp/127.0.0.1:1']}}")
    data = build_config_dict(SessionOptions(config_file=path, connect=["tcp/127.0.0.1:2"], mode="peer"))
    assert data["connect"]["endpoints"] == ["tcp/127.0.0.1:2"]
    assert data["mode"] == "peer"


def test_a_lossless_session_keeps_the_files_publication_rules_and_adds_its_own(tmp_path):
    path = tmp_path / "q.json5"
    path.write_text("{qos: {publication: [{key_exprs: ['a/**'], config: {priority: 'data_high'}}]}}")
    data = build_config_dict(SessionOptions(config_file=path, lossless=True))
    own = {"key_exprs": ["a/**"], "config": {"priority": "data_high"}}
    assert data["qos"]["publication"] == [own, LOSSLESS_PUBLICATION]
    assert isinstance(_config(SessionOptions(config_file=path, lossless=True)), zenoh.Config)
    assert "qos" not in build_config_dict(SessionOptions())
    path.write_text("{qos: {publication: {}}}")
    with pytest.raises(SessionConfigError, match="qos.publication"):
        _config(SessionOptions(config_file=path, lossless=True))


def test_defaults_match_the_shipped_client_config():
    built = build_config_dict(SessionOptions())
    shipped = build_config_dict(SessionOptions(config_file=config_dir() / "planner.json5"))
    assert built == shipped


@pytest.mark.parametrize(
    "text, message",
    [("{mode: 'client',", "not valid JSON5"), ("[1, 2]", "object at the top level"), ("{mode: 'boss'}", "not one of")],
)
def test_bad_config_files_give_clear_errors(tmp_path, text, message):
    path = tmp_path / "broken.json5"
    path.write_text(text)
    with pytest.raises(SessionConfigError, match=message):
        _config(SessionOptions(config_file=path))


def test_missing_config_file(tmp_path):
    with pytest.raises(SessionConfigError, match="cannot read"):
        _config(SessionOptions(config_file=tmp_path / "nope.json5"))


def test_config_is_a_real_zenoh_config():
    assert isinstance(_config(SessionOptions()), zenoh.Config)


def test_a_port_in_use_is_said_in_one_line_without_zenoh_s_source_locations(router):
    with pytest.raises(RouterUnreachable) as refused:
        open_session(SessionOptions(mode="router", listen=[router]), "router")
    message = str(refused.value)
    assert f"cannot listen on {router}: the port is in use" in message and "--router auto" in message
    assert "\n" not in message and ".rs:" not in message
