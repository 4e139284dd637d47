"""The results table: one row per (world, mode), Markdown and CSV."""

from __future__ import annotations

import csv
import statistics
from collections import defaultdict
from pathlib import Path

COLUMNS = ("world", "mode", "runs", "goal_pct", "collision_runs", "stuck_runs", "timeout_runs",
           "median_time_to_goal_s", "median_path_length_m", "median_feedback_points", "median_min_clearance_m",
           "max_pose_error_m")
HEADERS = ("world", "mode", "runs", "goal reached", "collisions", "stuck", "timeout", "median time to goal",
           "median path length", "median feedback points", "median min clearance", "worst pose error")


def _median(values: list[float]) -> float | None:
    return round(statistics.median(values), 2) if values else None


def rows(summaries: list[dict]) -> list[dict]:
    groups: dict[tuple[str, str], list[dict]] = defaultdict(list)
    for s in summaries:
        groups[(s["world"], s["mode"])].append(s)
    out = []
    for (world, mode), runs in groups.items():
        goals = [r for r in runs if r["outcome"] == "goal"]
        clearances = [r["min_clearance_m"] for r in runs if r.get("min_clearance_m") is not None]
        out.append({
            "world": world, "mode": mode, "runs": len(runs),
            "goal_pct": round(100.0 * len(goals) / len(runs), 1),
            "collision_runs": sum(r["outcome"] == "collision" or r.get("collisions", 0) > 0 for r in runs),
            "stuck_runs": sum(r["outcome"] == "stuck" for r in runs),
            "timeout_runs": sum(r["outcome"] == "timeout" for r in runs),
            "median_time_to_goal_s": _median([r["sim_time_s"] for r in goals]),
            "median_path_length_m": _median([r["path_length_m"] for r in runs]),
            "median_feedback_points": _median([r["feedback_points"] for r in runs]),
            "median_min_clearance_m": _median(clearances),
            # the localisation the maps were drawn with: a bad one explains odd runs
            "max_pose_error_m": max((r["pose_error_m"]["max"] for r in runs if r.get("pose_error_m")), default=None),
        })
    return out


def _cell(value) -> str:
    return "–" if value is None else (f"{value:g}" if isinstance(value, float) else str(value))


def markdown(table: list[dict]) -> str:
    lines = ["| " + " | ".join(HEADERS) + " |", "|" + "---|" * len(HEADERS)]
    for row in table:
        cells = [_cell(row[c]) for c in COLUMNS]
        cells[3] += " %"
        for i in (7,):
            cells[i] = cells[i] + (" s" if row[COLUMNS[i]] is not None else "")
        for i in (8, 10, 11):
            cells[i] = cells[i] + (" m" if row[COLUMNS[i]] is not None else "")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write(table: list[dict], out: Path, stem: str = "results") -> tuple[Path, Path]:
    md, csv_path = out / f"{stem}.md", out / f"{stem}.csv"
    md.write_text(markdown(table))
    with open(csv_path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=COLUMNS)
        writer.writeheader()
        writer.writerows(table)
    return md, csv_path
