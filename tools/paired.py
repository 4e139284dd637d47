"""The low-level host's CPU share in two checkouts at once: a git revision against
the working tree, each its own router, simulator and host, started together so
that both see the same spell of a noisy machine, with the order swapped every
round. Alternating runs of one code spread by more than the changes we weigh
(0.065-0.09 cores within one code); runs side by side gave A/A
ratios of 1.01-1.05. Prints each round and the medians and ratio range.

    python3 -m tools.paired --base HEAD~1 --rounds 6 --clock sim

The base is checked out with ``git worktree add`` into a temporary directory and
removed after; each side's benchmark runs in its own checkout, with that
checkout's code for every process it starts.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

from lagr.hosting.argtypes import positive, positive_int

ROOT = Path(__file__).resolve().parent.parent
MEASURE = "from bench.lowlevel import _cpu_share; print(_cpu_share({seconds}, clock={clock!r}))"


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python3 -m tools.paired", description=__doc__.split("\n\n")[0])
    parser.add_argument("--base", default="HEAD", help="git revision to compare the working tree with (default HEAD)")
    parser.add_argument("--rounds", type=positive_int, default=6, help="rounds, order swapped each (default 6)")
    parser.add_argument("--seconds", type=positive, default=15.0, help="measured time a round (default 15)")
    parser.add_argument("--clock", choices=("sim", "wall"), default="sim",
                        help="the host on the simulator's clock or the system clock (default sim)")
    return parser


def _measure_both(trees: dict[str, Path], order: list[str], seconds: float, clock: str) -> dict[str, float]:
    procs = {}
    for name in order:
        procs[name] = subprocess.Popen([sys.executable, "-c", MEASURE.format(seconds=seconds, clock=clock)],
                                       cwd=trees[name], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        time.sleep(0.2)  # the second's stack starts while the first's sets up, not on top of it
    shares = {}
    for name, proc in procs.items():
        out, err = proc.communicate(timeout=seconds + 120)
        if proc.returncode != 0:
            raise RuntimeError(f"the {name} side failed (exit {proc.returncode}):\n{err.strip()[-2000:]}")
        shares[name] = float(out.split()[-1])
    return shares


def main(argv: Sequence[str] | None = None) -> int:
    args = _parser().parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="lagr-paired-") as tmp:
        base_tree = Path(tmp) / "base"
        made = subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "--detach", "-q", str(base_tree), args.base],
                              capture_output=True, text=True)
        if made.returncode != 0:
            print(f"tools.paired: cannot check out {args.base!r}: {made.stderr.strip()}", file=sys.stderr)
            return 2
        try:
            trees = {"base": base_tree, "tree": ROOT}
            results: dict[str, list[float]] = {"base": [], "tree": []}
            print(f"host CPU (cores), {args.clock} clock, base {args.base} against the working tree, "
                  f"{args.rounds} rounds of {args.seconds:g} s", flush=True)
            for index in range(args.rounds):
                order = ["base", "tree"] if index % 2 == 0 else ["tree", "base"]
                shares = _measure_both(trees, order, args.seconds, args.clock)
                for name, share in shares.items():
                    results[name].append(share)
                print(f"round {index + 1}: base {shares['base']:.4f}  tree {shares['tree']:.4f}  "
                      f"ratio {shares['tree'] / shares['base']:.3f}", flush=True)
        finally:
            subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(base_tree)],
                           capture_output=True)
    ratios = [t / b for b, t in zip(results["base"], results["tree"], strict=True)]
    print(f"median: base {statistics.median(results['base']):.4f}  tree {statistics.median(results['tree']):.4f}  "
          f"ratio {statistics.median(ratios):.3f} (range {min(ratios):.3f}-{max(ratios):.3f})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
