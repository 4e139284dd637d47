"""``lagr bench --base REV``: the same suites on a git revision and on the working tree, alternately, in one run.

These machines change speed two- to threefold within minutes, so a figure is only worth its ratio to the same
figure measured beside it. The revision is checked out with ``git worktree add`` into a temporary directory;
each round runs ``python3 -m bench.runner`` once in each checkout (the order swapped every round), each with
its own checkout's code for everything it starts: the checkout first on ``PYTHONPATH`` and a ``lagr`` of its
own first on ``PATH``. Each figure's ratio is new over base within a round; the table gives both sides'
medians and the ratios' median and range.
"""

from __future__ import annotations

import json
import os
import signal
import statistics
import subprocess
import sys
import tempfile
import threading
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LAGR_SHIM = "#!/bin/sh\nexec \"{python}\" -c 'import sys; from deploy.cli import main; sys.exit(main())' \"$@\"\n"


class BaseRunError(RuntimeError):
    """A checkout could not be made, or one side's benchmark run failed."""


@dataclass
class Compared:
    name: str
    unit: str
    base: list[float] = field(default_factory=list)
    new: list[float] = field(default_factory=list)

    @property
    def ratios(self) -> list[float]:
        return [n / b for b, n in zip(self.base, self.new, strict=False) if b not in (0, None) and n is not None]

    def as_dict(self) -> dict:
        ratios = self.ratios
        return {"name": self.name, "unit": self.unit, "base": self.base, "new": self.new, "ratios": ratios,
                "ratio_median": statistics.median(ratios) if ratios else None}


def _git(*args: str) -> str:
    result = subprocess.run(["git", "-C", str(ROOT), *args], capture_output=True, text=True, timeout=120)
    if result.returncode != 0:
        raise BaseRunError(f"git {' '.join(args)}: {result.stderr.strip().splitlines()[-1] if result.stderr else ''}")
    return result.stdout.strip()


def _run_side(tree: Path, bin_dir: Path, suites: list[str], quick: bool, out: Path, label: str) -> list[dict]:
    env = {**os.environ, "PATH": f"{bin_dir}{os.pathsep}{os.environ.get('PATH', '')}", "PYTHONPATH": str(tree)}
    argv = [sys.executable, "-m", "bench.runner", "--json", str(out), *(["--only", ",".join(suites)] if suites else []),
            *(["--quick"] if quick else [])]
    print(f"lagr bench --base: {label} ...", file=sys.stderr, flush=True)
    result = subprocess.run(argv, cwd=tree, env=env, capture_output=True, text=True, timeout=7200)
    if not out.exists():
        raise BaseRunError(f"the {label} run wrote no figures (exit {result.returncode}): "
                           f"{result.stderr.strip()[-1500:]}")
    return json.loads(out.read_text())


def _record(compared: dict[str, Compared], side: str, figure: dict) -> None:
    """One side's value of a figure, and of its peer (a figure of its own, named for the peer), if measured."""
    measured = [(figure["name"], figure.get("value"))]
    if figure.get("peer") and figure.get("peer_value") is not None:
        measured.append((f"{figure['name']} ({figure['peer']})", figure["peer_value"]))
    for name, value in measured:
        if value is not None:
            entry = compared.setdefault(name, Compared(name, figure.get("unit", "")))
            getattr(entry, side).append(float(value))


def run(base: str, suites: list[str], rounds: int, quick: bool) -> list[Compared]:
    """Every figure both sides measured, over ``rounds`` rounds."""
    try:
        revision = _git("rev-parse", "--verify", "--quiet", f"{base}^{{commit}}")
    except BaseRunError:
        raise BaseRunError(f"{base!r} is not a revision of the checkout at {ROOT}") from None
    compared: dict[str, Compared] = {}
    # SIGTERM (a job stopped, a session's end) as an exit, so that the worktree is removed on the way out
    previous = signal.signal(signal.SIGTERM, _exit_on_sigterm) if threading.current_thread() is \
        threading.main_thread() else None
    try:
        return _run_rounds(revision, suites, rounds, quick, compared)
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


def _exit_on_sigterm(_signum, _frame) -> None:
    raise SystemExit(128 + signal.SIGTERM)


def _run_rounds(revision: str, suites: list[str], rounds: int, quick: bool,
                compared: dict[str, Compared]) -> list[Compared]:
    with tempfile.TemporaryDirectory(prefix="lagr-bench-base-") as tmp:
        tmp_path = Path(tmp)
        base_tree = tmp_path / "base"
        _git("worktree", "add", "--detach", "--force", str(base_tree), revision)
        try:
            bin_dir = tmp_path / "bin"
            bin_dir.mkdir()
            shim = bin_dir / "lagr"
            shim.write_text(LAGR_SHIM.format(python=sys.executable))
            shim.chmod(0o755)
            trees = {"base": base_tree, "new": ROOT}
            for r in range(rounds):
                order = ("base", "new") if r % 2 == 0 else ("new", "base")
                for side in order:
                    label = f"round {r + 1}/{rounds}, {side} ({revision[:10] if side == 'base' else 'working tree'})"
                    for figure in _run_side(trees[side], bin_dir, suites, quick, tmp_path / f"{side}-{r}.json", label):
                        _record(compared, side, figure)
        finally:
            _git("worktree", "remove", "--force", str(base_tree))
    return [c for c in compared.values() if c.base and c.new]


def _fmt(value: float) -> str:
    return f"{value:.3g}" if abs(value) < 1000 else f"{value:.0f}"


def format_table(compared: list[Compared], base: str) -> str:
    header = ("figure", "unit", f"base ({base})", "new", "ratio new/base", "ratio range")
    rows = []
    for c in compared:
        ratios = c.ratios
        rows.append((c.name, c.unit, _fmt(statistics.median(c.base)), _fmt(statistics.median(c.new)),
                     f"{statistics.median(ratios):.3f}" if ratios else "-",
                     f"{min(ratios):.3f}-{max(ratios):.3f}" if ratios else "-"))
    widths = [max(len(str(row[i])) for row in [header, *rows]) for i in range(len(header))]
    lines = ["  ".join(str(cell).ljust(w) for cell, w in zip(row, widths, strict=True)).rstrip()
             for row in [header, *rows]]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)
