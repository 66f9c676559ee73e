#!/usr/bin/python3
"""Plots a `shadelab sweep` run: error against time (log–log, a series per core and mode, the
Pareto front marked) and error against tessellation per mode with the fitted convergence order.

    plot_sweep.py DIR        (reads DIR/sweep.json, writes DIR/error_vs_time.png, DIR/convergence.png)

shadelab compiles this script in and runs it after a sweep; it can also be run by hand.
"""
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def save(fig, path):
    """Writes the figure beside `path`, flushed, then renames it: never a half-written plot."""
    tmp = os.path.join(os.path.dirname(path), f".{os.path.basename(path)}.tmp.{os.getpid()}.png")
    try:
        with open(tmp, "wb") as f:
            fig.savefig(f, dpi=110, format="png")
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)

def fit_order(points):
    """-slope of log(error) against log(tessellation): the convergence order."""
    pts = [(math.log(t), math.log(e)) for t, e in points if e > 0]
    if len(pts) < 2:
        return None
    mx = sum(x for x, _ in pts) / len(pts)
    my = sum(y for _, y in pts) / len(pts)
    sxx = sum((x - mx) ** 2 for x, _ in pts)
    return -sum((x - mx) * (y - my) for x, y in pts) / sxx if sxx else None


def main(directory):
    data = json.load(open(f"{directory}/sweep.json"))
    runs = data["runs"]
    scene = data["scene"]

    fig, ax = plt.subplots(figsize=(8, 5.5))
    series = {}
    for r in runs:
        series.setdefault((r["core"], r["shading"], r["interp"]), []).append(r)
    markers = {"flat": "s", "gouraud": "o", "phong": "^"}
    for (core, mode, interp), rs in sorted(series.items()):
        label = f"{core} {mode}" + (" (screen)" if interp == "screen" else "")
        ax.loglog([1e3 * r["seconds"] for r in rs], [r["rmse"] for r in rs], markers[mode],
                  linestyle="none", alpha=0.75, label=label,
                  fillstyle="none" if core == "scanline" else "full")
    front = [r for r in data["pareto"]]
    front.sort(key=lambda r: r["seconds"])
    ax.loglog([1e3 * r["seconds"] for r in front], [r["rmse"] for r in front], "k-", lw=1.2, label="Pareto front")
    ax.set_xlabel("frame time (ms, median)")
    ax.set_ylabel("RMSE against the true surface (linear RGB)")
    ax.set_title(f"{scene}: error against time, {data['width']}×{data['height']}")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8, ncol=2)
    fig.tight_layout()
    save(fig, f"{directory}/error_vs_time.png")

    fig, ax = plt.subplots(figsize=(8, 5.5))
    spp = max(r["spp"] for r in runs)
    for mode in ["flat", "gouraud", "phong"]:
        pts = sorted((r["tessellation"], r["rmse_interior"]) for r in runs
                     if r["core"] == "raycast" and r["shading"] == mode and r["spp"] == spp)
        if not pts:
            continue
        order = fit_order(pts)
        ax.loglog([t for t, _ in pts], [e for _, e in pts], markers[mode] + "-",
                  label=f"{mode}: order {order:.2f}" if order is not None else mode)
    ax.set_xlabel("tessellation t")
    ax.set_ylabel("interior RMSE (pixels wholly on one object in both)")
    ax.set_title(f"{scene}: convergence, ray-cast core, {spp} spp")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
    fig.tight_layout()
    save(fig, f"{directory}/convergence.png")


if __name__ == "__main__":
    main(sys.argv[1])
