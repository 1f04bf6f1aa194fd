"""The t-sweep figure: valid shots per iteration count against the sin^2 law, and the
split of the shots over the valid trajectories at the best t."""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING

from matplotlib.axes import Axes

from .common import save_figure, subplots

if TYPE_CHECKING:
    from ..studies.t_sweep import SweepRow, TrajectoryCount, TSweep


def _valid_shots(ax: Axes, rows: Sequence[SweepRow], title: str) -> None:
    """Bars of the measured valid shots per t, the expected ones as a line."""
    ts = [r.iterations for r in rows]
    ax.bar(ts, [r.valid_shots for r in rows], color="#4c72b0", label="measured valid shots")
    ax.plot(ts, [r.expected_valid for r in rows], "o-", color="#dd8452",
            label="shots x sin²((2t+1)θ)")
    ax.set_xlabel("Grover iterations t")
    ax.set_ylabel("valid shots")
    ax.set_xticks(ts)
    ax.legend(loc="lower center")
    ax.set_title(title or "valid shots per iteration count")


def _trajectory_split(ax: Axes, split: Sequence[TrajectoryCount], best_t: int) -> None:
    """One bar per valid trajectory (its non-null codes) with its shots at the best t."""
    labels = ["-".join(map(str, tc.primitives)) for tc in split]
    ax.bar(range(len(split)), [tc.count for tc in split], color="#55a868")
    ax.set_xticks(range(len(split)), labels, rotation=60, fontsize=8)
    ax.set_xlabel("trajectory (non-null primitive codes)")
    ax.set_ylabel("shots")
    ax.set_title(f"trajectories at t = {best_t}")


def plot_sweep(sweep: TSweep, path: str | Path, title: str = "") -> Path:
    """PNG of a t-sweep: valid shots per t with the theoretical curve, and the frequency
    of each valid trajectory at the best t."""
    fig, (ax1, ax2) = subplots(1, 2, figsize=(11, 4), gridspec_kw={"width_ratios": [3, 2]})
    _valid_shots(ax1, sweep.rows, title)
    _trajectory_split(ax2, sweep.trajectory_counts, sweep.best.iterations)
    return save_figure(fig, path)
