"""docs/performance.md's table of figures against a base revision, made from ``lagr bench --base`` runs.

Each run is kept as a file in ``docs/performance/`` (the figures ``lagr bench --json`` wrote, with the command
and the commit it ran on); the table between the page's ``<!-- figures:begin -->`` and ``<!-- figures:end -->``
is made from them, so the page holds no figure that was typed by hand.

    lagr bench --only system --quick --base bef1828 --json /tmp/system.json
    python3 -m tools.performance_page record /tmp/system.json --name system \\
        --command "lagr bench --only system --quick --base bef1828"
    python3 -m tools.performance_page          # rewrite the table
    python3 -m tools.performance_page --check  # exit 1 if the page is not what the runs make
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PAGE = ROOT / "docs" / "performance.md"
RUNS = ROOT / "docs" / "performance"
BEGIN, END = "<!-- figures:begin -->", "<!-- figures:end -->"

# The figures the table shows, in its order, with their targets (a ratio to the base unless it says ms).
SHOWN = {
    "system.cpu_s_per_sim_s": "≤ 0.5",
    "system.rtf_lockstep": "≥ 2",
    "system.wall_s_per_run": "–",
    "system.peak_rss_mb": "–",
    "sim.render_ms": "≤ 0.33",
    "sim.render_ms_forest": "≤ 0.33",
    "sim.cpu_share_rtf1": "–",
    "eye.pair_ms": "≤ 0.5",
    "eye.pair_ms_640": "≤ 0.5",
}
GREATER_IS_BETTER = {"system.rtf_lockstep"}


def _number(value: float, unit: str) -> str:
    text = f"{value:.3g}" if abs(value) < 100 else f"{value:.0f}"
    return f"{text} {unit}".strip() if unit not in ("x", "") else text


def _meets(name: str, ratio: float, target: str) -> str:
    if target == "–":
        return "–"
    bound = float(target.split()[1])
    met = ratio >= bound if name in GREATER_IS_BETTER else ratio <= bound
    return f"{target}, {'met' if met else 'not met'}"


def table(runs: dict[str, dict]) -> str:
    """The Markdown table of every shown figure found in ``runs`` (name → the recorded run)."""
    lines = ["| figure | ratio new / base (median, range) | new | base | target | run |", "|---|---|---|---|---|---|"]
    found = {}
    for run_name, run in sorted(runs.items()):
        for figure in run["figures"]:
            found.setdefault(figure["name"], (run_name, figure))
    for name, target in SHOWN.items():
        if name not in found:
            continue
        run_name, f = found[name]
        ratios = f["ratios"]
        new, base = (_number(statistics.median(f[side]), f["unit"]) for side in ("new", "base"))
        spread = f"({min(ratios):.2f}–{max(ratios):.2f})"
        lines.append(f"| `{name}` | **{f['ratio_median']:.2f}** {spread} | {new} | {base} | "
                     f"{_meets(name, f['ratio_median'], target)} | {run_name} |")
    lines.append("")
    for run_name, run in sorted(runs.items()):
        rounds = len(run["figures"][0]["ratios"])
        lines.append(f"- {run_name}: `{run['command']}` on commit {run['commit'][:7]}, {rounds} rounds.")
    return "\n".join(lines)


def load_runs() -> dict[str, dict]:
    return {path.stem: json.loads(path.read_text()) for path in sorted(RUNS.glob("*.json"))}


def page_with(text: str, generated: str) -> str:
    start, end = text.index(BEGIN) + len(BEGIN), text.index(END)
    return text[:start] + "\n" + generated + "\n" + text[end:]


def record(source: Path, name: str, command: str) -> Path:
    figures = json.loads(source.read_text())
    if not (isinstance(figures, list) and figures and "ratios" in figures[0]):
        raise SystemExit(f"{source}: not the --json of a lagr bench --base run")
    commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True, cwd=ROOT).stdout.strip()
    RUNS.mkdir(parents=True, exist_ok=True)
    out = RUNS / f"{name}.json"
    out.write_text(json.dumps({"command": command, "commit": commit, "figures": figures}, indent=1) + "\n")
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python3 -m tools.performance_page", description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="exit 1 if docs/performance.md is not current")
    sub = parser.add_subparsers(dest="action")
    rec = sub.add_parser("record", help="keep a lagr bench --base --json file as a run of the page")
    rec.add_argument("json", type=Path)
    rec.add_argument("--name", required=True, help="the run's name in the table (e.g. system)")
    rec.add_argument("--command", required=True, help="the lagr bench command that made it")
    args = parser.parse_args(argv)
    if args.action == "record":
        print(f"wrote {record(args.json, args.name, args.command)}")
    current = PAGE.read_text()
    wanted = page_with(current, table(load_runs()))
    if args.check:
        if wanted != current:
            print("docs/performance.md is not current: run python3 -m tools.performance_page", file=sys.stderr)
            return 1
        return 0
    PAGE.write_text(wanted)
    print(f"wrote {PAGE}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
