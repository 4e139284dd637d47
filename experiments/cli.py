"""``lagr experiment``: the paper's cul-de-sac experiments and a wider suite.

``lagr experiment paper`` runs the paper's four modes on ``cul_de_sac``,
``--runs`` seeded runs each; ``lagr experiment suite`` runs every mode plus the
pessimistic baseline on the other shipped worlds and on random cul-de-sacs.
Every run is a full distributed ``lagr up`` (separate processes over Zenoh,
lock-step) with its recording and summary in ``OUT/WORLD/MODE/seed-N/``. The
results table (Markdown and CSV), one representative figure per mode and a
vote plot at a vetoed moment are written to ``OUT``. Finished runs are not
run again: rerun the same command to resume. ``lagr experiment drift RUN.mcap...``
measures, from recordings, how far the pose drifts against what the robot saw
a while ago (experiments/pose_drift.py); ``lagr experiment coast RUN.mcap...``
how far the robot turns on when told to stop turning (experiments/turn_coast.py).
"""

from __future__ import annotations

import argparse
import json
import shutil
import statistics
import sys
import threading
import time
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

from experiments.random_worlds import write_random_worlds
from experiments.runs import RunSpec, run_one
from experiments.table import rows, write
from experiments.vote_plot import vote_figure
from lagr.hosting.argtypes import non_negative_int, positive, positive_int
from lagr.vehicle.vehicle_profile import add_vehicle_argument, command_line_name
from planner_host.modes import MODES, PAPER_MODES
from sim_bridge.world import WorldError, load_world

SUITE_WORLDS = ("open_field", "forest", "narrow_passage", "mud_field")
def progress(done: int, total: int, started: float, label: str) -> None:
    elapsed = time.monotonic() - started
    eta = elapsed / done * (total - done) if done else 0.0
    bar = "#" * int(30 * done / total) + "-" * (30 - int(30 * done / total))
    print(f"[{bar}] {done}/{total}  {label}  elapsed {elapsed / 60:.1f} min, ETA {eta / 60:.1f} min", flush=True)


def describe(summary: dict) -> str:
    return (f"{summary['outcome']} after {summary['sim_time_s']:.0f} s sim"
            + (" (already done)" if summary.get("resumed") else f" ({summary.get('run_wall_s', 0):.0f} s wall)"))


def run_all(specs: list[RunSpec], jobs: int = 1) -> list[tuple[RunSpec, dict]]:
    """Every run, ``jobs`` at a time (each its own ``lagr up``, router port and namespace); the results in the
    specs' order. In lock-step a run is the same beside others as alone, only slower."""
    results: dict[int, tuple[RunSpec, dict]] = {}
    running: dict[int, str] = {}
    lock = threading.Lock()
    started = time.monotonic()
    progress(0, len(specs), started, "starting")

    def one(i: int, spec: RunSpec) -> None:
        label = f"{spec.world_name} {spec.mode} seed {spec.seed}"
        with lock:
            running[i] = label
            if jobs > 1:
                print(f"  running: {'; '.join(running.values())}", flush=True)
        try:
            summary = run_one(spec, ns=f"run{i}" if jobs > 1 else None)
        except (RuntimeError, OSError) as exc:
            with lock:
                running.pop(i)
                print(f"  {label}: FAILED: {exc}", flush=True)
            return
        with lock:
            running.pop(i)
            results[i] = (spec, summary)
            progress(len(results), len(specs), started, f"{label}: {describe(summary)}")

    with ThreadPoolExecutor(max_workers=jobs) as pool:
        futures = [pool.submit(one, i, spec) for i, spec in enumerate(specs)]
        try:
            for future in futures:
                future.result()
        except KeyboardInterrupt:
            for future in futures:
                future.cancel()
            raise
    return [results[i] for i in sorted(results)]


def representative(runs: list[tuple[RunSpec, dict]]) -> tuple[RunSpec, dict]:
    """The run with the group's most common outcome and the median sim time among those."""
    outcomes = [s["outcome"] for _, s in runs]
    common = max(set(outcomes), key=outcomes.count)
    same = sorted((r for r in runs if r[1]["outcome"] == common), key=lambda r: r[1]["sim_time_s"])
    return same[len(same) // 2]


def figures(results: list[tuple[RunSpec, dict]], out: Path) -> list[Path]:
    made = []
    groups: dict[tuple[str, str], list] = {}
    for spec, summary in results:
        groups.setdefault((spec.world_name, spec.mode), []).append((spec, summary))
    for (world, mode), runs in groups.items():
        spec, summary = representative(runs)
        target = out / "figures" / f"{world}-{mode}.png"
        target.parent.mkdir(parents=True, exist_ok=True)
        if (spec.out / "figure.png").exists():
            shutil.copyfile(spec.out / "figure.png", target)
            made.append(target)
        if spec.recording.exists():
            votes = vote_figure(spec.recording, out / "figures" / f"{world}-{mode}-votes.png",
                                f"{world}, {mode}, seed {spec.seed}")
            if votes is not None:
                made.append(votes)
    return made


def expectations(table: list[dict]) -> list[str]:
    lines = []
    for row in table:
        expected = MODES[row["mode"]].expected if row["mode"] in MODES else None
        if row["world"] == "cul_de_sac" and expected is not None:
            lines.append(f"{row['mode']}: paper: {expected.text} — ours: {'yes' if expected.holds(row) else 'NO'} "
                         f"({row['goal_pct']:g} % goal, {row['collision_runs']} of {row['runs']} collided)")
    return lines


def report(results: list[tuple[RunSpec, dict]], out: Path, stem: str) -> None:
    table = rows([s for _, s in results])
    md, csv_path = write(table, out, stem)
    made = figures(results, out)
    (out / f"{stem}.json").write_text(json.dumps([s for _, s in results], indent=1, default=str))
    print()
    print(md.read_text())
    for line in expectations(table):
        print(line)
    walls = [s.get("run_wall_s") for _, s in results if s.get("run_wall_s")]
    if walls:
        print(f"\nmedian wall time per run: {statistics.median(walls):.0f} s")
    print(f"table: {md} and {csv_path}")
    for path in made:
        print(f"figure: {path}")


def main(argv: Sequence[str] | None = None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["drift"]:
        from experiments import pose_drift
        return pose_drift.main(argv[1:])
    if argv[:1] == ["coast"]:
        from experiments import turn_coast
        return turn_coast.main(argv[1:])
    p = argparse.ArgumentParser(prog="lagr experiment", description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="which", required=True, metavar="EXPERIMENT")
    sub.add_parser("drift", help="pose drift against truth at given lags, from recordings (--help for more)")
    sub.add_parser("coast", help="how far the robot turns on when told to stop, from recordings (--help for more)")
    paper = sub.add_parser("paper", help="the paper's four modes on cul_de_sac")
    suite = sub.add_parser("suite", help="every mode and the pessimistic baseline on more worlds")
    for q in (paper, suite):
        q.add_argument("--runs", type=positive_int, default=10, help="seeded runs per world and mode (default 10)")
        q.add_argument("--out", type=Path, default=None, help="output directory (default experiments-out/NAME)")
        q.add_argument("--modes", default=None, help="comma-separated subset of the modes")
        q.add_argument("--timeout", type=positive, default=240.0, help="sim seconds per run (default 240)")
        q.add_argument("--jobs", type=positive_int, default=1, metavar="N",
                       help="missions at once, each its own lagr up, router port and namespace (default 1; in "
                            "lock-step a run beside others is the same run as alone)")
        add_vehicle_argument(q)
    suite.add_argument("--random-worlds", type=non_negative_int, default=3, metavar="K",
                       help="random cul-de-sacs in the suite (default 3)")
    suite.add_argument("--worlds", default=None, help="comma-separated shipped world names or world YAML files "
                       "(default: the shipped suite)")
    args = p.parse_args(argv)
    out = args.out or Path("experiments-out") / args.which
    modes = PAPER_MODES if args.which == "paper" else tuple(MODES)
    if args.modes:
        modes = tuple(m.strip() for m in args.modes.split(","))
        unknown = [m for m in modes if m not in MODES]
        if unknown:
            p.error(f"unknown mode(s) {', '.join(unknown)}; modes: {', '.join(MODES)}")
    if args.which == "paper":
        worlds = [("cul_de_sac", "cul_de_sac")]
    else:
        names = SUITE_WORLDS if not args.worlds else tuple(w.strip() for w in args.worlds.split(","))
        worlds = [(w, Path(w).stem if w.endswith((".yaml", ".yml")) else w) for w in names]
        for path in write_random_worlds(out / "worlds", list(range(1, args.random_worlds + 1))):
            worlds.append((str(path), path.stem))
    try:
        for world, _ in worlds:
            load_world(world, args.vehicle)
    except WorldError as exc:
        p.error(str(exc))
    specs = [RunSpec(world, name, mode, seed, out / name / mode / f"seed-{seed}", timeout_s=args.timeout,
                     vehicle=command_line_name(args.vehicle))
             for world, name in worlds for mode in modes for seed in range(args.runs)]
    print(f"lagr experiment {args.which}: {len(specs)} runs ({len(worlds)} world(s) x {len(modes)} mode(s) x "
          f"{args.runs} seed(s)) into {out}", flush=True)
    try:
        results = run_all(specs, args.jobs)
    except KeyboardInterrupt:
        print("\ninterrupted; finished runs are kept — rerun the same command to resume", file=sys.stderr)
        return 130
    if not results:
        print("no run finished", file=sys.stderr)
        return 1
    report(results, out, "results")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
