"""The noise-sweep figure: P(valid) against t per noise model, P(valid) at the best t
against the two-qubit error with the error budget, and one bar per fake device."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from matplotlib.axes import Axes

from .common import save_figure, subplots


def _interval(points: list[Mapping[str, float]]) -> list[list[float]]:
    """Error bars (below, above) of estimates with a ``low``..``high`` interval."""
    return [[p["p_valid"] - p["low"] for p in points], [p["high"] - p["p_valid"] for p in points]]


def _p_valid_per_t(ax: Axes, report: Mapping[str, Any], title: str) -> None:
    """P(valid) against t for every noise level, with the noiseless law and M/N."""
    ts = report["iterations"]
    ax.plot(ts, report["sin2_law"], "k--", label="sin²((2t+1)θ), noiseless")
    for point in report["points"]:
        rows = point["rows"]
        ax.errorbar(ts, [r["p_valid"] for r in rows], yerr=_interval(rows),
                    marker="o", capsize=2, label=f"P2 = {point['p2']:.3g}")
    ax.axhline(report["random_guess"], color="grey", lw=1, label="random guess M/N")
    ax.set_xlabel("Grover iterations t")
    ax.set_ylabel("P(valid)")
    ax.set_xticks(ts)
    ax.legend(fontsize=7)
    ax.set_title(title or "P(valid) under depolarizing noise")


def _p_valid_per_p2(ax: Axes, report: Mapping[str, Any]) -> None:
    """P(valid) at the best t against P2 (the sweep's points over the threshold search's),
    the error budget and the threshold bracket, on a log axis."""
    grid = {e["p2"]: e for e in (report["threshold"] or {}).get("evaluated", [])}
    for point in report["points"]:
        v = point["verdict"]
        grid[point["p2"]] = {"p2": point["p2"], "p_valid": v["p_valid"], "low": v["low"],
                             "high": v["high"]}
    xs = sorted(grid)
    ax.errorbar(xs, [grid[x]["p_valid"] for x in xs], yerr=_interval([grid[x] for x in xs]),
                marker="o", capsize=2, label="measured, best t (95 % interval)")
    budget = {p["p2"]: max(r["budget_p_valid"] for r in p["rows"]) for p in report["points"]}
    if budget:
        bx = sorted(budget)
        ax.plot(bx, [budget[x] for x in bx], "s:", label="error budget F·P_ideal + (1-F)·M/N")
    ax.axhline(report["random_guess"], color="grey", lw=1, label="random guess M/N")
    th = report["threshold"]
    if th and th["estimate_p2"]:
        ax.axvspan(th["last_beating_p2"], th["first_failing_p2"], color="#f2c0c0", alpha=0.5,
                   label="threshold bracket")
    ax.set_xscale("log")
    ax.set_xlabel("two-qubit depolarizing error P2 (P1 = ratio x P2)")
    ax.set_ylabel("P(valid) at the best t")
    ax.legend(fontsize=7)


def _devices(ax: Axes, devices: list[dict], guess: float) -> None:
    """One bar per fake device: P(valid) at the best t under its noise model."""
    names = [d["model"].split(":", 1)[1] for d in devices]
    verdicts = [d["verdict"] for d in devices]
    ax.bar(range(len(devices)), [v["p_valid"] for v in verdicts], yerr=_interval(verdicts),
           capsize=3, color="#55a868")
    ax.set_xticks(range(len(devices)), names, rotation=30, fontsize=8)
    ax.axhline(guess, color="grey", lw=1, label="random guess M/N")
    ax.set_ylabel("P(valid) at the best t")
    ax.set_title("fake devices (their noise models)")
    ax.legend(fontsize=7)


def plot_noise_sweep(report: Mapping[str, Any], path: str | Path, title: str = "") -> Path:
    """PNG of a noise sweep (the ``noise-sweep`` command's JSON): P(valid) against t per
    noise model with the sin^2 law and M/N; P(valid) at the best t against P2 with the error
    budget; one bar per fake device when the sweep ran any."""
    devices = report["devices"]
    fig, axes = subplots(1, 3 if devices else 2, figsize=(15 if devices else 11, 4.2))
    _p_valid_per_t(axes[0], report, title)
    _p_valid_per_p2(axes[1], report)
    if devices:
        _devices(axes[2], devices, report["random_guess"])
    return save_figure(fig, path)
