"""The paper's Fig. 4 from a recording: every controller's votes over the
actions at one arbiter cycle, their vetoes, the sum, the plan's direction
and the choice — at a moment when the plan's direction is vetoed."""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from bag.mcap_io import read_messages  # noqa: E402
from lagr.wire import messages  # noqa: E402
from lagr.wire.keys import Keys  # noqa: E402

VOTES = "lagr_msgs/msg/Votes"


def vetoed_moment(recording: Path, ns: str | None = None):
    """(sim time, Votes) of the first cycle whose plan direction is vetoed while some
    action is still allowed; failing that, the cycle with the most vetoed actions."""
    key = Keys.resolve(ns).votes()
    best, best_vetoed = None, -1
    for m in read_messages(recording):
        if m.key != key:
            continue
        v = messages.decode(m.data, VOTES)
        t = m.log_time_ns / 1e9
        if v.plan_vetoed and v.chosen >= 0:
            return t, v
        n = int(np.count_nonzero(v.vetoed))
        if n > best_vetoed and v.chosen >= 0:
            best, best_vetoed = (t, v), n
    return best


def plot_votes(path: Path, t: float, v, title: str) -> Path:
    angles = np.degrees(np.asarray(v.angles, float))
    n = len(v.controllers)
    votes = np.asarray(v.votes, float).reshape(n, -1)
    vetoes = np.asarray(v.vetoes, bool).reshape(n, -1)
    fig, (ax, axv) = plt.subplots(2, 1, figsize=(9, 6), dpi=110, sharex=True,
                                  gridspec_kw={"height_ratios": [3, 1]})
    for i, name in enumerate(v.controllers):
        ax.plot(angles, votes[i], lw=1.2, label=name)
    ax.plot(angles, np.asarray(v.total, float), color="black", lw=2.4, label="sum")
    vetoed = np.asarray(v.vetoed, bool)
    for a in angles[vetoed]:
        ax.axvspan(a - 2.5, a + 2.5, color="red", alpha=0.12, lw=0)
    if not math.isnan(v.plan_direction):
        ax.axvline(math.degrees(v.plan_direction), color="tab:green", ls="--", lw=1.5,
                   label="plan direction" + (" (vetoed)" if v.plan_vetoed else ""))
    if v.chosen >= 0:
        ax.axvline(angles[v.chosen], color="tab:blue", lw=1.8, label="chosen")
    ax.set_ylabel("vote")
    ax.legend(fontsize=7, loc="upper right", ncol=2)
    ax.set_title(title, fontsize=9)
    ax.grid(alpha=0.3)
    for i in range(n):
        axv.scatter(angles[vetoes[i]], np.full(int(vetoes[i].sum()), i), marker="s", s=12, color="red")
    axv.set_yticks(range(n), v.controllers, fontsize=7)
    axv.set_xlabel("action: steering direction relative to the heading (deg)")
    axv.set_title("vetoes", fontsize=8)
    axv.set_xlim(-180, 180)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)
    return path


def vote_figure(recording: Path, path: Path, label: str, ns: str | None = None) -> Path | None:
    moment = vetoed_moment(recording, ns)
    if moment is None:
        return None
    t, v = moment
    what = "plan direction vetoed" if v.plan_vetoed else "most actions vetoed"
    return plot_votes(path, t, v, f"{label}: votes at t = {t:.1f} s ({what})")
