"""The code base is ruff clean, keeps the dependency rule, and stands alone."""

from __future__ import annotations

import ast
import pathlib
import re
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
HOSTS = ["eye", "planner_host", "lowlevel", "sim_bridge"]
# processes that join the robot's network like a host (recording, the ROS 2 node): the same rule
HOST_LIKE_TOOLS = ["bag", "ros2_bridge"]


@pytest.mark.scenario
def test_ruff_clean():
    result = subprocess.run([sys.executable, "-m", "ruff", "check", str(ROOT)], capture_output=True, text=True,
                            timeout=120)
    assert result.returncode == 0, result.stdout + result.stderr


def _imported_top_levels(path: pathlib.Path) -> set[str]:
    tree = ast.parse(path.read_text())
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


def test_dependency_rule():
    broken = []
    for package in ["lagr", *HOSTS, *HOST_LIKE_TOOLS]:
        forbidden = {"deploy", "bench", "experiments", "tools", *HOSTS, *HOST_LIKE_TOOLS} - {package}
        for path in (ROOT / package).rglob("*.py"):
            bad = _imported_top_levels(path) & forbidden
            if bad:
                broken.append(f"{path.relative_to(ROOT)} imports {sorted(bad)}")
    assert not broken, "\n".join(broken)


# Built from pieces so that this file does not match itself.
_HISTORY = re.compile("|".join([
    r"\b" + "sess" + r"ions? ?[0-9]",  # work numbered by stages of development
    r"\.\./" + "shared",  # a path out of the repository
    r"(?-i:DES" + r"IGN\.md)",  # the design brief (in capitals: rmw_zenoh's design.md is not it)
    "before" + "-stop",  # a hook outside the repository
    # history told in a reference page, code or test (it belongs in CHANGELOG.md and commit messages)
    r"\b20[0-9]{2}-[01][0-9]-[0-3][0-9]\b",  # a date
    r"\bbefore\b[^.;:]{0,60}\b(existed|was (added|written|built|introduced|there))\b",
    r"\b(was|were) " + "tried\\b",
    r"\bwe (first|then|once|used to|tried|found)\b",
    r"\bonce (at|on) [0-9.]+ s on CI\b",  # a run's log
]), re.IGNORECASE)


_TEXT_SUFFIXES = {".py", ".md", ".yaml", ".toml", ".txt", ".cfg", ".json5", ".dbc", ".sh", ".csv", ""}


def _repository_text_files() -> list[pathlib.Path]:
    """The checkout's own text files: not git's, caches, build output or experiment results."""
    def ours(path: pathlib.Path) -> bool:
        parts = path.relative_to(ROOT).parts
        return not any(p.startswith(".") and p != ".ci" or p == "__pycache__" or p.endswith(".egg-info")
                       or p in {"experiments-out", "build", "dist"} for p in parts)
    return [p for p in ROOT.rglob("*") if p.is_file() and p.suffix in _TEXT_SUFFIXES and ours(p)
            and p.name != "CHANGELOG.md"]


def test_no_file_tells_of_development_stages_or_leans_outside_the_repository():
    """Docs, code and tests describe the system as it is; the story goes in the changelog and commits."""
    found = []
    for path in _repository_text_files():
        rel = path.relative_to(ROOT)
        if _HISTORY.search(str(rel)):
            found.append(f"{rel} (its name)")
        try:
            text = path.read_text()
        except UnicodeDecodeError:
            continue
        for n, line in enumerate(text.splitlines(), 1):
            if _HISTORY.search(line):
                found.append(f"{rel}:{n}: {line.strip()[:80]}")
    assert not found, "\n".join(found[:40])


@pytest.mark.parametrize(("line", "history"), [
    # (each built from pieces, so that this file does not match itself)
    ("### Measured (one run of each, 2026-12" + "-14)", True),
    ("Bef" + "ore the back-out existed a robot stood in the corner.", True),
    ("What was " + "tried, and whether it is in the code:", True),
    ("We " + "first measured the eye alone.", True),
    ("the runs parted (once at 23.7 s " + "on CI)", True),
    ("Before each next tick the simulator waits for every member.", False),
    ("The eye remembers what the cameras no longer see.", False),
    ("a lever measured side by side, and whether it is kept", False),
])
def test_history_is_found_the_way_a_reader_would_find_it(line, history):
    assert bool(_HISTORY.search(line)) is history
