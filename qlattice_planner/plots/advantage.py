"""The advantage figure: time and work of Grover search against classical search as the
problems grow (``qlattice-plan advantage --plot``)."""

from __future__ import annotations

from collections import defaultdict
from pathlib import Path
from typing import TYPE_CHECKING

from matplotlib.axes import Axes

from .common import save_figure, subplots

if TYPE_CHECKING:
    from ..studies.advantage import AdvantageCurve, AdvantageRow

_COLORS = {"quantum": "#c44e52", "astar": "#4c72b0", "random": "#55a868"}


def _by_lattice(rows) -> dict[str, list[AdvantageRow]]:
    groups: dict[str, list[AdvantageRow]] = defaultdict(list)
    for r in rows:
        groups[f"{r.width}x{r.height}"].append(r)
    return {k: sorted(v, key=lambda r: r.search_space) for k, v in groups.items()}


def _times(ax: Axes, curve: AdvantageCurve) -> None:
    """Seconds per search against N: Grover (fault-tolerant estimate), A*, random."""
    markers = "osD^v<>"
    for (name, rows), marker in zip(_by_lattice(curve.rows).items(), markers):
        n = [r.search_space for r in rows]
        q = [(r.search_space, r.quantum_s) for r in rows if r.quantum_s is not None]
        if q:
            ax.plot(*zip(*q), marker + "-", color=_COLORS["quantum"],
                    label=f"Grover (BBHT, FT runtime), {name}")
        ax.plot(n, [r.astar_s for r in rows], marker + "--", color=_COLORS["astar"],
                label=f"A* (measured), {name}")
        rnd = [(r.search_space, r.random_s) for r in rows if r.random_s]
        if rnd:
            ax.plot(*zip(*rnd), marker + ":", color=_COLORS["random"],
                    label=f"random sampling (measured), {name}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("search space N = (2^m)^d")
    ax.set_ylabel("time per plan (s)")
    ax.set_title("time: Grover on a fault-tolerant machine vs classical search")
    ax.legend(fontsize=6, loc="upper left")


def _work(ax: Axes, curve: AdvantageCurve) -> None:
    """Oracle calls against classical expansions (the paper's query comparison)."""
    rows = sorted(curve.rows, key=lambda r: r.search_space)
    n = [r.search_space for r in rows]
    ax.plot(n, [r.bbht_calls or float("nan") for r in rows], "o", color=_COLORS["quantum"],
            label="Grover: BBHT expected oracle calls")
    ax.plot(n, [r.astar_expansions for r in rows], "s", color=_COLORS["astar"],
            label="A*: expansions")
    ax.plot(n, [r.random_guesses or float("nan") for r in rows], "D", color=_COLORS["random"],
            label="random sampling: N/M guesses")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("search space N")
    ax.set_ylabel("queries")
    ax.set_title("work: oracle calls vs classical steps")
    ax.legend(fontsize=7)


def _break_even(ax: Axes, curve: AdvantageCurve) -> None:
    """Babbush et al.'s break-even time per classical expansion vs the measured one."""
    rows = sorted((r for r in curve.rows if r.break_even_s), key=lambda r: r.search_space)
    n = [r.search_space for r in rows]
    ax.plot(n, [r.break_even_s or float("nan") for r in rows], "o", color=_COLORS["quantum"],
            label="break-even time per A* expansion")
    ax.plot(n, [r.astar_s_per_expansion for r in rows], "s", color=_COLORS["astar"],
            label="measured time per A* expansion")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("search space N")
    ax.set_ylabel("seconds per expansion")
    ax.set_title("classical wins while its expansion is below the break-even")
    ax.legend(fontsize=7)


def plot_advantage(curve: AdvantageCurve, path: str | Path) -> Path:
    """PNG of the advantage curve: times, queries and the break-even per expansion."""
    fig, axes = subplots(1, 3, figsize=(16, 4.8))
    _times(axes[0], curve)
    _work(axes[1], curve)
    _break_even(axes[2], curve)
    return save_figure(fig, path)
