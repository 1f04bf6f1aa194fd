"""Figures: the t-sweep bar chart with the sin^2 law and the trajectory split."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def plot_sweep(sweep: dict, path: str | Path, title: str = "") -> Path:
    """Bar chart of valid shots per t with the theoretical curve, and the
    frequency of each valid trajectory at the best t; written as PNG."""
    rows = sweep["rows"]
    ts = [r["iterations"] for r in rows]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4), gridspec_kw={"width_ratios": [3, 2]})
    ax1.bar(ts, [r["valid_shots"] for r in rows], color="#4c72b0", label="measured valid shots")
    ax1.plot(ts, [r["expected_valid"] for r in rows], "o-", color="#dd8452",
             label="shots x sin²((2t+1)θ)")
    ax1.set_xlabel("Grover iterations t")
    ax1.set_ylabel("valid shots")
    ax1.set_xticks(ts)
    ax1.legend(loc="lower center")
    ax1.set_title(title or "valid shots per iteration count")
    split = sweep["trajectory_counts"]
    labels = ["-".join(map(str, tc["primitives"])) for tc in split]
    ax2.bar(range(len(split)), [tc["count"] for tc in split], color="#55a868")
    ax2.set_xticks(range(len(split)), labels, rotation=60, fontsize=8)
    ax2.set_xlabel("trajectory (non-null primitive codes)")
    ax2.set_ylabel("shots")
    best = max(rows, key=lambda r: r["valid_shots"])
    ax2.set_title(f"trajectories at t = {best['iterations']}")
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
