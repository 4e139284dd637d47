"""Write docs/cli.md, the command-line reference, from the commands' own argparse parsers.

    python3 -m tools.cli_reference            # rewrite docs/cli.md
    python3 -m tools.cli_reference --check    # exit 1 if docs/cli.md is not current

Every ``lagr`` subcommand (``deploy.cli.SUBCOMMANDS``), the subcommands of
those that have them, and every host's ``python -m`` entry point: each one's
``--help``, as argparse prints it at a fixed width, so the page cannot drift
from the code (``tests/test_cli_reference.py`` checks it is current).
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import io
import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "cli.md"
WIDTH = "100"

# Commands with subcommands of their own: their names, in the order the page lists them.
NESTED = {
    "experiment": ("paper", "suite", "drift", "coast"),
    "bag": ("info", "recover", "export-can", "add-view"),
}
HOSTS = {
    "python -m sim_bridge": ("sim_bridge.host", "main"),
    "python -m lowlevel": ("lowlevel.host", "main"),
    "python -m eye": ("eye.host", "main"),
    "python -m planner_host": ("planner_host.host", "main"),
    "python -m experiments.fuzz": ("experiments.fuzz", "main"),
}


def help_text(main: Callable[[list[str]], object], argv: list[str]) -> str:
    """What ``main(argv + ['--help'])`` prints."""
    out = io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.suppress(SystemExit):
        main([*argv, "--help"])
    return out.getvalue().rstrip() + "\n"


def commands() -> list[tuple[str, Callable, list[str]]]:
    """(what a user types, the main to call, the arguments before --help) for every command."""
    from deploy.cli import SUBCOMMANDS
    from deploy.cli import main as lagr_main

    found: list[tuple[str, Callable, list[str]]] = [("lagr", lagr_main, [])]
    for name, (module, _) in sorted(SUBCOMMANDS.items()):
        main = importlib.import_module(module).main
        found.append((f"lagr {name}", main, []))
        found += [(f"lagr {name} {sub}", main, [sub]) for sub in NESTED.get(name, ())]
    for typed, (module, attr) in HOSTS.items():
        found.append((typed, getattr(importlib.import_module(module), attr), []))
    return found


def page() -> str:
    old = os.environ.get("COLUMNS")
    os.environ["COLUMNS"] = WIDTH  # argparse wraps to the terminal's width
    try:
        sections = [(typed, help_text(main, argv)) for typed, main, argv in commands()]
    finally:
        if old is None:
            del os.environ["COLUMNS"]
        else:
            os.environ["COLUMNS"] = old
    lines = [
        "# Command-line reference",
        "",
        "Every command's `--help`, generated from its parser by `python3 -m tools.cli_reference`",
        "(`tests/test_cli_reference.py` fails when this page is not current). Exit codes and what to do",
        "about common errors: [troubleshooting.md](troubleshooting.md).",
        "",
        *[f"- [`{typed}`](#{anchor(typed)})" for typed, _ in sections],
        "",
    ]
    for typed, text in sections:
        lines += [f"## {typed}", "", "```text", text.rstrip(), "```", ""]
    return "\n".join(lines)


def anchor(heading: str) -> str:
    """The anchor GitHub makes of a heading."""
    return "".join(c for c in heading.lower().replace(" ", "-") if c.isalnum() or c in "-_")


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python3 -m tools.cli_reference", description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="only check that docs/cli.md is current")
    args = parser.parse_args(argv)
    text = page()
    if args.check:
        current = PAGE.exists() and PAGE.read_text() == text
        verdict = "current" if current else "NOT current: run python3 -m tools.cli_reference"
        print(f"{PAGE.relative_to(ROOT)} is {verdict}")
        return 0 if current else 1
    PAGE.write_text(text)
    print(f"wrote {PAGE.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
