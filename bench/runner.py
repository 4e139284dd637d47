"""``lagr bench``: run the benchmark suite, print a table, write JSON.

Each entry of ``SUITES`` is a module with ``run(quick: bool) -> list[Figure]``;
its key is the figure prefix ``--only`` selects by (``--only zenoh,codec``).
``machine.probe_ms`` (bench/machine.py), timed before the first suite and after
each, says how fast the machine was while they ran; ``machine.steal_share``, how
much of its CPU time a hypervisor took meanwhile, run and suite by suite.
"""

from __future__ import annotations

import argparse
import importlib
import json
import math
import statistics
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from bench.figures import Figure
from bench.machine import CpuTimes, cpu_times, probe_ms, steal_share
from lagr.hosting.argtypes import bounded

SUITES: dict[str, str] = {
    "codec": "bench.codec",
    "zenoh": "bench.zenoh_latency",
    "sim": "bench.sim",
    "lowlevel": "bench.lowlevel",
    "eye": "bench.eye",
    "planner": "bench.planner",
    "record": "bench.record",
    "ros2": "bench.ros2",
    "system": "bench.system",
}


def _fmt(value: float | None) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "-"
    if abs(value) >= 100:
        return f"{value:.0f}"
    if abs(value) >= 1:
        return f"{value:.2f}"
    return f"{value:.3g}"


def format_table(figures: list[Figure]) -> str:
    header = ("figure", "value", "unit", "target", "meets", "peer", "peer value", "ratio")
    rows = [
        (
            f.name,
            _fmt(f.value),
            f.unit,
            f.target or "-",
            {True: "yes", False: "NO", None: "-"}[f.meets],
            f.peer or "-",
            _fmt(f.peer_value),
            _fmt(f.ratio),
        )
        for f in figures
    ]
    widths = [max(len(str(r[i])) for r in [header, *rows]) for i in range(len(header))]
    lines = ["  ".join(str(c).ljust(w) for c, w in zip(row, widths, strict=True)).rstrip() for row in [header, *rows]]
    lines.insert(1, "  ".join("-" * w for w in widths))
    notes = [f"  {f.name}: {f.note}" for f in figures if f.note]
    return "\n".join(lines + (["", "notes:", *notes] if notes else []))


def machine_figure(probes: list[tuple[str, float]]) -> Figure:
    """The machine's speed over the run: the median probe, each probe in the note."""
    values = [ms for _, ms in probes]
    return Figure("machine.probe_ms", statistics.median(values), "ms", peer="slowest probe", peer_value=max(values),
                  note="fixed CPU work (bench/machine.py), lower is faster; " +
                       ", ".join(f"{when} {ms:.2f}" for when, ms in probes))


def steal_figure(suites: list[tuple[str, CpuTimes | None, CpuTimes | None]]) -> Figure | None:
    """The hypervisor's share of the machine's CPU time from the first suite's start to the last one's
    end, each suite's (name, before, after) in the note; None where the machine does not say."""
    if not suites or (whole := steal_share(suites[0][1], suites[-1][2])) is None:
        return None
    shares = [(name, share) for name, before, after in suites if (share := steal_share(before, after)) is not None]
    worst = max(shares, key=lambda item: item[1], default=None)
    return Figure("machine.steal_share", whole, "share", peer=f"most, in {worst[0]}" if worst else "",
                  peer_value=worst[1] if worst else None,
                  note="CPU time the hypervisor took (/proc/stat steal; 0 on bare metal): while it does, "
                       "nothing of ours runs and latencies stretch; " +
                       ", ".join(f"{name} {share * 100:.1f} %" for name, share in shares))


def _against_base(args: argparse.Namespace, wanted: list[str]) -> int:
    from bench import against_base

    try:
        compared = against_base.run(args.base, wanted, args.rounds, args.quick)
    except against_base.BaseRunError as exc:
        print(f"lagr bench: --base {args.base}: {exc}", file=sys.stderr)
        return 1
    print(against_base.format_table(compared, args.base))
    if args.json:
        args.json.write_text(json.dumps([c.as_dict() for c in compared], indent=2) + "\n")
        print(f"wrote {args.json}", file=sys.stderr)
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="lagr bench", description=__doc__.splitlines()[0])
    parser.add_argument("--only", metavar="NAMES", help=f"comma-separated figure prefixes ({', '.join(SUITES)})")
    parser.add_argument("--json", metavar="FILE", type=Path, help="also write the figures as JSON")
    parser.add_argument("--quick", action="store_true", help="fewer repetitions (a smoke run, noisier figures)")
    parser.add_argument("--base", metavar="REV",
                        help="also run the suites on git revision REV, alternately with the working tree, and print "
                             "each figure's ratio new/base (the way to weigh a change on a machine whose speed varies)")
    parser.add_argument("--rounds", type=bounded(3, integer=True), default=3, metavar="N",
                        help="with --base: rounds, each running both sides, the order swapped every round "
                             "(default 3, at least 3)")
    args = parser.parse_args(argv)
    wanted = [n.strip() for n in args.only.split(",")] if args.only else list(SUITES)
    unknown = [n for n in wanted if n.split(".")[0] not in SUITES]
    if unknown:
        parser.error(f"unknown benchmark(s) {', '.join(unknown)}; known: {', '.join(SUITES)}")
    if args.base:
        return _against_base(args, wanted if args.only else [])
    figures: list[Figure] = []
    failed = []
    probes = [("start", probe_ms())]
    stolen: list[tuple[str, CpuTimes | None, CpuTimes | None]] = []  # (suite, before, after)
    for suite in dict.fromkeys(n.split(".")[0] for n in wanted):
        print(f"lagr bench: running {suite} ...", file=sys.stderr, flush=True)
        start, before = time.monotonic(), cpu_times()
        try:
            results = importlib.import_module(SUITES[suite]).run(quick=args.quick)
        except Exception as exc:  # one broken suite must not cost the others' figures
            print(f"lagr bench: {suite} failed: {type(exc).__name__}: {exc}", file=sys.stderr, flush=True)
            failed.append(suite)
            continue
        finally:
            stolen.append((suite, before, cpu_times()))
            probes.append((f"after {suite}", probe_ms()))
        # a suite's own name selects all it measures; a longer prefix selects figures
        figures += [f for f in results if suite in wanted or any(f.name.startswith(n) for n in wanted)]
        print(f"lagr bench: {suite} done in {time.monotonic() - start:.1f} s", file=sys.stderr, flush=True)
    figures.append(machine_figure(probes))
    if (steal := steal_figure(stolen)) is not None:
        figures.append(steal)
    print(format_table(figures))
    if args.json:
        args.json.write_text(json.dumps([f.as_dict() for f in figures], indent=2) + "\n")
        print(f"wrote {args.json}", file=sys.stderr)
    if failed:
        print(f"lagr bench: failed suites: {', '.join(failed)}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
