#!/usr/bin/python3
"""Plots a `shadelab sweep` run: error against time (log–log, a colour per core and mode, a
marker per spp, each point barred with its timing spread, the Pareto front drawn and only its
points labelled, each with its run, where the label overlaps no other) and error against tessellation per mode with the fitted convergence
order, on plain tick labels.

    plot_sweep.py DIR        (reads DIR/sweep.json, writes DIR/error_vs_time.png, DIR/convergence.png,
                              and for a scene with shadow maps DIR/shadows.png)

shadows.png: for each shading mode at the finest tessellation and fewest spp, the scanline
core's error against its time as its shadow maps grow (each point labelled with its size), and
the ray-cast core's traced shadow beside it (a star).

shadelab compiles this script in and runs it after a sweep, on a staging folder whose plots it
then commits with the sweep's other files; it can also be run by hand. Exit 5: matplotlib is
missing; exit 3: a plot could not be written (one line on stderr says why).
"""
import json
import math
import os
import sys

try:
    import matplotlib
except ImportError:  # exit 5: shadelab says "no plots: matplotlib is missing" and goes on
    print("plot_sweep.py: matplotlib is missing", file=sys.stderr)
    sys.exit(5)

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.ticker import (FixedLocator, FuncFormatter, LogLocator,  # noqa: E402
                               NullFormatter)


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


def plain_log_ticks(axis, values=None):
    """Ticks a reader reads: 1, 2, 5, 10, … (or the values given), written as plain numbers."""
    if values:
        axis.set_major_locator(FixedLocator(sorted(set(values))))
    else:
        axis.set_major_locator(LogLocator(base=10, subs=(1, 2, 5)))
    axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
    axis.set_minor_formatter(NullFormatter())


SPP_MARKERS = {1: "o", 4: "s", 9: "D", 16: "^", 25: "v", 36: "P", 49: "X", 64: "*"}


# Where a label may sit beside its point (points of offset), nearest first.
LABEL_OFFSETS = [(5, 4), (5, -11), (-5, 4), (-5, -11), (5, 14), (-5, 14), (5, -21), (-5, -21),
                 (12, 24), (-12, 24), (12, -31), (-12, -31)]


def label_front(fig, ax, front):
    """Labels each point of the Pareto front with its run (core, mode, tessellation, spp), at the
    first of LABEL_OFFSETS where its box overlaps no label placed before it, the legend, or the
    plot's edge; a point with no free place goes unlabelled rather than overlapped. Returns the
    labels placed, as (run, text, box in display pixels)."""
    renderer = fig.canvas.get_renderer()
    taken = [ax.get_legend().get_window_extent(renderer)] if ax.get_legend() else []
    inside = ax.get_window_extent(renderer)
    placed = []
    for r in front:
        text = f"{r['core']} {r['shading']} t{r['tessellation']} {r['spp']}spp"
        for dx, dy in LABEL_OFFSETS:
            label = ax.annotate(text, (1e3 * r["seconds"], r["rmse"]), fontsize=7,
                                xytext=(dx, dy), textcoords="offset points",
                                ha="left" if dx > 0 else "right",
                                bbox=dict(boxstyle="square,pad=0.1", fc="white", ec="none",
                                          alpha=0.8))
            box = label.get_window_extent(renderer)
            free = (box.x0 >= inside.x0 and box.x1 <= inside.x1 and box.y0 >= inside.y0
                    and box.y1 <= inside.y1 and not any(box.overlaps(t) for t in taken))
            if free:
                taken.append(box)
                placed.append((r, text, box))
                break
            label.remove()
    return placed


def main(directory):
    data = json.load(open(f"{directory}/sweep.json"))
    runs = data["runs"]
    scene = data["scene"]

    # Error against time: a colour per core × mode, a marker per spp (hollow: scanline), each
    # point labelled with its tessellation, and the spread of its timed frames as a bar.
    fig, ax = plt.subplots(figsize=(9, 6))
    series = {}
    for r in runs:
        series.setdefault((r["core"], r["shading"], r["interp"]), []).append(r)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    handles = []
    for k, ((core, mode, interp), rs) in enumerate(sorted(series.items())):
        colour = colours[k % len(colours)]
        label = f"{core} {mode}" + (" (screen)" if interp == "screen" else "")
        for r in rs:
            x, y = 1e3 * r["seconds"], r["rmse"]
            lo = 1e3 * r.get("seconds_min", r["seconds"])
            hi = 1e3 * r.get("seconds_max", r["seconds"])
            ax.errorbar([x], [y], xerr=[[x - lo], [hi - x]], color=colour, alpha=0.8, lw=0.8,
                        marker=SPP_MARKERS.get(r["spp"], "o"), markersize=6,
                        fillstyle="none" if core == "scanline" else "full", linestyle="none")
        handles.append(Line2D([], [], color=colour, marker="o", linestyle="none",
                              fillstyle="none" if core == "scanline" else "full", label=label))
    for spp in sorted({r["spp"] for r in runs}):
        handles.append(Line2D([], [], color="grey", marker=SPP_MARKERS.get(spp, "o"),
                              linestyle="none", label=f"{spp} spp"))
    front = sorted(data["pareto"], key=lambda r: r["seconds"])
    ax.plot([1e3 * r["seconds"] for r in front], [r["rmse"] for r in front], "k-", lw=1.2)
    handles.append(Line2D([], [], color="black", label="Pareto front"))
    ax.set_xscale("log")
    ax.set_yscale("log")
    plain_log_ticks(ax.xaxis)
    plain_log_ticks(ax.yaxis)
    ax.set_xlabel("frame time (ms: the median; the bar, min to max of the timed frames)")
    ax.set_ylabel("RMSE against the true surface (linear RGB)")
    ax.set_title(f"{scene}: error against time, {data['width']}×{data['height']}\n"
                 f"the Pareto front's points labelled: core, mode, tessellation tN, samples a pixel",
                 fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(handles=handles, fontsize=8, ncol=2)
    fig.tight_layout()
    label_front(fig, ax, front)
    save(fig, f"{directory}/error_vs_time.png")

    fig, ax = plt.subplots(figsize=(8, 5.5))
    spp = max(r["spp"] for r in runs)
    markers = {"flat": "s", "gouraud": "o", "phong": "^"}
    tessellations = []
    # The ray-cast core's convergence, or the first core's when the sweep has no ray-cast runs.
    cores = [r["core"] for r in runs]
    core = "raycast" if "raycast" in cores else cores[0]
    for mode in ["flat", "gouraud", "phong"]:
        pts = sorted((r["tessellation"], r["rmse_interior"]) for r in runs
                     if r["core"] == core and r["shading"] == mode and r["spp"] == spp
                     and r["rmse_interior"] > 0)
        if not pts:
            continue
        tessellations += [t for t, _ in pts]
        order = fit_order(pts)
        ax.loglog([t for t, _ in pts], [e for _, e in pts], markers[mode] + "-",
                  label=f"{mode}: order {order:.2f}" if order is not None else mode)
    if tessellations:
        plain_log_ticks(ax.xaxis, tessellations)
        plain_log_ticks(ax.yaxis)
        ax.set_xlabel("tessellation t")
        ax.set_ylabel("interior RMSE (pixels wholly on one object in both)")
        ax.set_title(f"{scene}: convergence, {core} core, {spp} spp")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend()
        fig.tight_layout()
        save(fig, f"{directory}/convergence.png")
    else:  # nothing to draw: no file rather than an empty plot
        plt.close(fig)

    mapped = [r for r in runs if r.get("shadow_map", 0) > 0]
    if mapped:
        plot_shadows(directory, data, runs)


def plot_shadows(directory, data, runs):
    """The shadow-map error falling with its size against its time, the rays beside it."""
    fig, ax = plt.subplots(figsize=(8, 5.5))
    t_top = max(r["tessellation"] for r in runs)
    spp = min(r["spp"] for r in runs)
    colours = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for k, mode in enumerate(["flat", "gouraud", "phong"]):
        pick = [r for r in runs if r["shading"] == mode and r["tessellation"] == t_top
                and r["spp"] == spp and r["interp"] == "perspective"]
        maps = sorted((r for r in pick if r["core"] == "scanline"), key=lambda r: r["shadow_map"])
        rays = [r for r in pick if r["core"] == "raycast"]
        if not maps and not rays:
            continue
        colour = colours[k % len(colours)]
        if maps:
            ax.plot([1e3 * r["seconds"] for r in maps], [r["rmse"] for r in maps], "o-",
                    color=colour, fillstyle="none", label=f"scanline {mode}: shadow maps")
            for r in maps:
                ax.annotate(f"{r['shadow_map']}²", (1e3 * r["seconds"], r["rmse"]), fontsize=7,
                            color=colour, xytext=(3, 3), textcoords="offset points")
        for r in rays:
            ax.plot([1e3 * r["seconds"]], [r["rmse"]], "*", markersize=12, color=colour,
                    label=f"raycast {mode}: shadow rays")
    ax.set_xscale("log")
    ax.set_yscale("log")
    plain_log_ticks(ax.xaxis)
    plain_log_ticks(ax.yaxis)
    ax.set_xlabel("frame time (ms, median)")
    ax.set_ylabel("RMSE against the true surfaces and their exact shadows")
    ax.set_title(f"{data['scene']}: shadow maps against rays, t{t_top}, {spp} spp")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    save(fig, f"{directory}/shadows.png")


if __name__ == "__main__":
    try:
        main(sys.argv[1])
    except OSError as e:  # a full disk, a folder that cannot be written: one line, exit 3
        print(f"plot_sweep.py: {e.filename or sys.argv[1]}: {e.strerror or e}", file=sys.stderr)
        sys.exit(3)
