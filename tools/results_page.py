"""docs/results.md from experiment outputs: the tables, the expectations, the check and the figures.

    python3 -m tools.results_page --paper experiments-out/paper --suite experiments-out/suite \
        --check experiments-out/check --commit TABLES_COMMIT --check-commit CHECK_COMMIT

``--paper``: ``lagr experiment paper --runs 10`` with the pessimistic mode as
well; ``--suite``: ``lagr experiment suite``; ``--check``: ``lagr experiment
paper --runs 10`` on the code to compare run by run. The page's prose is
``tools/results_page.template.md``; the figures are copied into
``docs/results/`` under the names the page links.
"""

from __future__ import annotations

import argparse
import json
import shutil
from pathlib import Path

from experiments.cli import PAPER_MODES, expectations  # the experiments compose the hosts; tools read them
from experiments.table import markdown, rows

ROOT = Path(__file__).resolve().parents[1]
TEMPLATE = Path(__file__).with_name("results_page.template.md")
PAGE = ROOT / "docs" / "results.md"
FIGURES = ROOT / "docs" / "results"
SUITE_FIGURES = (("narrow_passage", "feedback"), ("narrow_passage", "pessimistic"),
                 ("random_cul_de_sac_3", "feedback"), ("random_cul_de_sac_3", "pessimistic"))
SAME = ("outcome", "sim_time_s", "path_length_m", "feedback_points", "min_clearance_m")


def _summaries(out: Path, stem: str = "results") -> list[dict]:
    return json.loads((out / f"{stem}.json").read_text())


def _table(summaries: list[dict], modes: tuple[str, ...]) -> list[dict]:
    table = {(r["world"], r["mode"]): r for r in rows(summaries)}
    return [table[("cul_de_sac", m)] for m in modes if ("cul_de_sac", m) in table]


def check_table(table_runs: list[dict], check_runs: list[dict]) -> tuple[str, int, int]:
    """The check's runs against the table's of the same mode and seed: Markdown, runs equal, runs compared."""
    by_key = {(s["mode"], s["seed"]): s for s in table_runs}
    lines = ["| mode | seed | outcome | sim time | path length | feedback points | min clearance | the same |",
             "|---|---|---|---|---|---|---|---|"]
    same = compared = 0
    for s in sorted(check_runs, key=lambda s: (PAPER_MODES.index(s["mode"]), s["seed"])):
        before = by_key.get((s["mode"], s["seed"]))
        equal = before is not None and all(before[k] == s[k] for k in SAME)
        compared += before is not None
        same += equal
        lines.append(f"| {s['mode']} | {s['seed']} | {s['outcome']} | {s['sim_time_s']:g} s | "
                     f"{s['path_length_m']:g} m | {s['feedback_points']} | {s['min_clearance_m']} m | "
                     f"{'yes' if equal else 'no' if before else '(not in the table)'} |")
    return "\n".join(lines) + "\n", same, compared


def copy_figures(paper: Path, suite: Path) -> list[Path]:
    FIGURES.mkdir(parents=True, exist_ok=True)
    wanted = [(paper / "figures" / f"cul_de_sac-{m}{kind}.png", f"cul_de_sac-{m}{kind}.png")
              for m in PAPER_MODES for kind in ("", "-votes")]
    wanted.append((paper / "figures" / "cul_de_sac-pessimistic.png", "cul_de_sac-pessimistic.png"))
    wanted += [(suite / "figures" / f"{w}-{m}.png", f"{w}-{m}.png") for w, m in SUITE_FIGURES]
    copied = []
    for source, name in wanted:
        if source.exists():
            shutil.copyfile(source, FIGURES / name)
            copied.append(FIGURES / name)
    return copied


def page(paper: Path, suite: Path, check: Path, commit: str, check_commit: str) -> str:
    paper_runs, suite_runs, check_runs = _summaries(paper), _summaries(suite), _summaries(check)
    four = _table(paper_runs, PAPER_MODES)
    check_md, same, compared = check_table(paper_runs, check_runs)
    suite_rows = [r for r in rows(suite_runs) if r["world"] != "cul_de_sac"]
    text = TEMPLATE.read_text()
    for key, value in {
        "COMMIT": commit,
        "CHECK_COMMIT": check_commit,
        "PAPER_TABLE": markdown(four).rstrip(),
        "EXPECTATIONS": "\n".join(f"- {line}" for line in expectations(four)),
        "PESSIMISTIC_TABLE": markdown(_table(paper_runs, ("pessimistic",))).rstrip(),
        "SUITE_TABLE": markdown(suite_rows).rstrip(),
        "CHECK_TABLE": check_md.rstrip() + f"\n\n{same} of {compared} runs the same in every column.",
        "CHECK_SUMMARY": f"{same} of the {compared} runs of the paper's modes come out the same in every column",
    }.items():
        text = text.replace("{{" + key + "}}", value)
    return text


def main() -> int:
    parser = argparse.ArgumentParser(prog="python3 -m tools.results_page", description=__doc__.split("\n\n")[0])
    parser.add_argument("--paper", type=Path, required=True, help="lagr experiment paper --runs 10 output")
    parser.add_argument("--suite", type=Path, required=True, help="lagr experiment suite output")
    parser.add_argument("--check", type=Path, required=True, help="lagr experiment paper --runs 10 output, newer code")
    parser.add_argument("--commit", required=True, help="the commit the tables were made on")
    parser.add_argument("--check-commit", required=True, help="the commit the check was made on")
    args = parser.parse_args()
    PAGE.write_text(page(args.paper, args.suite, args.check, args.commit, args.check_commit))
    for path in copy_figures(args.paper, args.suite):
        print(f"figure: {path.relative_to(ROOT)}")
    print(f"wrote {PAGE.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
