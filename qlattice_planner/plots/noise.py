"""The noise-sweep figure: P(valid) against t per noise model, P(valid) at the best t
against the two-qubit error with the error budget, and one bar per fake device."""

from __future__ import annotations

from pathlib import Path

from matplotlib.axes import Axes

from ..noise.stats import Estimate
from ..studies.noise_report import NoiseSweepReport
from ..studies.noise_sweep import NoiseRow, NoisyPoint
from .common import save_figure, subplots


def _interval(values: list[NoiseRow] | list[Estimate]) -> list[list[float]]:
    """Error bars (below, above) of estimates with a ``low``..``high`` interval."""
    return [[v.p_valid - v.low for v in values], [v.high - v.p_valid for v in values]]


def _p_valid_per_t(ax: Axes, report: NoiseSweepReport, title: str) -> None:
    """P(valid) against t for every noise level, with the noiseless law and M/N."""
    ts = report.baseline.iterations
    ax.plot(ts, report.baseline.sin2, "k--", label="sin²((2t+1)θ), noiseless")
    for point in report.points:
        rows = list(point.rows)
        ax.errorbar(ts, [r.p_valid for r in rows], yerr=_interval(rows),
                    marker="o", capsize=2, label=f"P2 = {point.p2:.3g}")
    ax.axhline(report.baseline.random_guess, color="grey", lw=1, label="random guess M/N")
    ax.set_xlabel("Grover iterations t")
    ax.set_ylabel("P(valid)")
    ax.set_xticks(ts)
    ax.legend(fontsize=7)
    ax.set_title(title or "P(valid) under depolarizing noise")


def _p_valid_per_p2(ax: Axes, report: NoiseSweepReport) -> None:
    """P(valid) at the best t against P2 (the sweep's points over the threshold search's),
    the error budget and the threshold bracket, on a log axis."""
    th = report.threshold
    grid: dict[float, Estimate] = {p2: p.verdict.estimate for p2, p in
                                   (th.evaluated if th is not None else ())}
    grid.update({p.p2: p.verdict.estimate for p in report.points if p.p2 is not None})
    xs = sorted(grid)
    ax.errorbar(xs, [grid[x].p_valid for x in xs], yerr=_interval([grid[x] for x in xs]),
                marker="o", capsize=2, label="measured, best t (95 % interval)")
    budget = {p.p2: max(r.budget_p_valid for r in p.rows) for p in report.points
              if p.p2 is not None}
    if budget:
        bx = sorted(budget)
        ax.plot(bx, [budget[x] for x in bx], "s:", label="error budget F·P_ideal + (1-F)·M/N")
    ax.axhline(report.baseline.random_guess, color="grey", lw=1, label="random guess M/N")
    if th is not None and th.last_beating is not None and th.first_failing is not None:
        ax.axvspan(th.last_beating, th.first_failing, color="#f2c0c0", alpha=0.5,
                   label="threshold bracket")
    ax.set_xscale("log")
    ax.set_xlabel("two-qubit depolarizing error P2 (P1 = ratio x P2)")
    ax.set_ylabel("P(valid) at the best t")
    ax.legend(fontsize=7)


def _devices(ax: Axes, devices: tuple[NoisyPoint, ...], guess: float) -> None:
    """One bar per fake device: P(valid) at the best t under its noise model."""
    names = [d.label.split(":", 1)[1] for d in devices]
    estimates = [d.verdict.estimate for d in devices]
    ax.bar(range(len(devices)), [e.p_valid for e in estimates], yerr=_interval(estimates),
           capsize=3, color="#55a868")
    ax.set_xticks(range(len(devices)), names, rotation=30, fontsize=8)
    ax.axhline(guess, color="grey", lw=1, label="random guess M/N")
    ax.set_ylabel("P(valid) at the best t")
    ax.set_title("fake devices (their noise models)")
    ax.legend(fontsize=7)


def plot_noise_sweep(report: NoiseSweepReport, path: str | Path, title: str = "") -> Path:
    """PNG of a noise sweep: P(valid) against t per noise model with the sin^2 law and M/N;
    P(valid) at the best t against P2 with the error budget; one bar per fake device when
    the sweep ran any."""
    devices = report.devices
    fig, axes = subplots(1, 3 if devices else 2, figsize=(15 if devices else 11, 4.2))
    _p_valid_per_t(axes[0], report, title)
    _p_valid_per_p2(axes[1], report)
    if devices:
        _devices(axes[2], devices, report.baseline.random_guess)
    return save_figure(fig, path)
