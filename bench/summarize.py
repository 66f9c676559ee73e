#!/usr/bin/python3
"""Summarises a shadelab_bench JSON run: docs/performance.md's target ratios (medians, one run), the
crossover triangle count at each resolution, the fitted growth exponents, and a plot.

    bench/summarize.py RESULTS.json… [--plot OUT.png] [--markdown OUT.md]
"""
import argparse
import json
import math
import re
import sys


def load(*paths):
    data = {"benchmarks": []}
    for path in paths:
        d = json.load(open(path))
        data.setdefault("context", d.get("context", {}))
        data["benchmarks"] += d["benchmarks"]
    medians = {}
    counters = {}
    for b in data["benchmarks"]:
        if b.get("run_type") == "aggregate" and b.get("aggregate_name") != "median":
            continue
        name = re.sub(r"/(real|manual)_time$", "", b.get("run_name", b["name"]))
        name = re.sub(r"/iterations:\d+", "", name)
        ms = b["real_time"] * {"ms": 1.0, "us": 1e-3, "ns": 1e-6, "s": 1e3}[b["time_unit"]]
        medians[name] = ms
        counters[name] = b
    # The floor is the fastest visibility-only loop measured for a scene and resolution: the
    # manual's minimal loop in each tile size and packet shape, and the core's own trace.
    floors = {}
    for name, ms in medians.items():
        m = re.match(r"floor/([^/]+)/([^/]+)/(.+)/(threads:\d+)$", name)
        if m:
            key = f"floor/{m.group(1)}/{m.group(2)}/{m.group(4)}"
            if key not in floors or ms < floors[key][0]:
                floors[key] = (ms, m.group(3))
    for key, (ms, variant) in floors.items():
        medians[key] = ms
        counters[key] = dict(counters.get(key, {}), variant=variant)
    return data.get("context", {}), medians, counters


def ratio_rows(t):
    rows = []

    def add(label, target, num, den, cmp):
        if num in t and den in t:
            r = t[num] / t[den]
            ok = r <= target if cmp == "<=" else r >= target
            rows.append((label, f"{t[num]:.2f} / {t[den]:.2f} ms", r, f"{cmp} {target}", ok))
        else:
            rows.append((label, "not measured", None, f"{cmp} {target}", None))

    hd = "1920x1080"
    for scene in ["teapot", "bunny", "sphere16128"]:
        for mode in ["flat", "gouraud"]:
            add(f"ray-cast {mode} ÷ floor, {scene}", 1.10, f"render/{scene}/{mode}/{hd}/raycast/threads:2",
                f"floor/{scene}/{hd}/threads:2", "<=")
        add(f"ray-cast phong ÷ floor, {scene}", 1.30, f"render/{scene}/phong/{hd}/raycast/threads:2",
            f"floor/{scene}/{hd}/threads:2", "<=")
    for scene in ["sphere16128", "bunny"]:
        add(f"scanline gouraud ÷ llvmpipe gouraud, {scene}", 0.50, f"render/{scene}/gouraud/{hd}/scanline/threads:2",
            f"llvmpipe/{scene}/gouraud/{hd}", "<=")
        add(f"scanline phong ÷ llvmpipe GLSL phong, {scene}", 0.70, f"render/{scene}/phong/{hd}/scanline/threads:2",
            f"llvmpipe/{scene}/phong/{hd}", "<=")
    for scene in ["teapot", "bunny"]:  # diagnostics: the manual's minimal loop against the floor
        add(f"(manual minimal loop, 8×8 tiles, 4×4 packets) ÷ floor, {scene}", 99,
            f"floor/{scene}/{hd}/tile:8/packet:4/threads:2", f"floor/{scene}/{hd}/threads:2", "<=")
    for scene in ["teapot", "bunny", "sphere16128"]:
        for core in ["raycast", "scanline"]:
            add(f"1 ÷ 2 threads, {core} gouraud, {scene}", 1.85, f"render/{scene}/gouraud/{hd}/{core}/threads:1",
                f"render/{scene}/gouraud/{hd}/{core}/threads:2", ">=")
        add(f"1 ÷ 2 threads, floor, {scene}", 1.85, f"floor/{scene}/{hd}/threads:1", f"floor/{scene}/{hd}/threads:2", ">=")
    return rows


def sweep(t, kind, res, mode="gouraud"):
    """[(triangles, ms)] of one series of the sphere sweep."""
    pts = []
    for name, ms in t.items():
        m = re.match(r"(render|floor|llvmpipe)/sphere(\d+)/(.*)$", name)
        if not m or m.group(1) != kind.split(":")[0]:
            continue
        rest = m.group(3)
        if kind.startswith("render:"):
            want = f"{mode}/{res}/{kind.split(':')[1]}/threads:2"
        elif kind == "floor":
            want = f"{res}/threads:2"
        else:
            want = f"{mode}/{res}"
        if rest == want:
            pts.append((int(m.group(2)), ms))
    return sorted(pts)


def fit(points):
    """Least-squares slope and intercept of log(y) against log(x)."""
    if len(points) < 2:
        return None
    xs = [math.log(x) for x, _ in points]
    ys = [math.log(y) for _, y in points]
    mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
    sxx = sum((x - mx) ** 2 for x in xs)
    b = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sxx
    return b, my - b * mx


def crossover(rc, sl):
    """The triangle count where the ray-cast core becomes faster than the scanline core."""
    both = sorted(set(x for x, _ in rc) & set(x for x, _ in sl))
    a, b = dict(rc), dict(sl)
    for lo, hi in zip(both, both[1:]):
        d0, d1 = math.log(a[lo] / b[lo]), math.log(a[hi] / b[hi])
        if d0 > 0 >= d1:
            f = d0 / (d0 - d1)
            return math.exp(math.log(lo) + f * (math.log(hi) - math.log(lo)))
    if both and a[both[0]] <= b[both[0]]:
        return f"≤ {both[0]} (ray-cast faster throughout)"
    return f"> {both[-1]} (scanline faster throughout)" if both else None


def threads_of(name):
    """The thread count a benchmark's name ends with ("…/threads:2"), or "?"."""
    m = re.search(r"threads:(\d+)", name)
    return m.group(1) if m else "?"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("results", nargs="+")
    ap.add_argument("--plot")
    ap.add_argument("--markdown")
    args = ap.parse_args()
    context, t, counters = load(*args.results)
    out = []
    host = context.get("host_name", "?")
    # How many repetitions each median is of, as the results record it.
    # The repetitions per kind of benchmark (its name's first part: render, floor, build, …).
    kinds = {}
    for name, b in counters.items():
        if b.get("repetitions"):
            kinds.setdefault(b["repetitions"], set()).add(name.split("/")[0])
    if kinds:
        of = "; ".join(f"{', '.join(sorted(k))}: {r} repetition{'' if r == 1 else 's'}"
                       for r, k in sorted(kinds.items(), reverse=True))
    else:
        of = "repetitions unknown"
    out.append(f"Machine: {context.get('num_cpus', '?')} CPUs at {context.get('mhz_per_cpu', '?')} MHz ({host}), "
               f"{context.get('date', '')}; medians from one run ({of}); the thread count is in each "
               f"row's name or label.\n")
    out.append("| ratio | times | measured | target | holds |")
    out.append("|---|---|---|---|---|")
    for label, times, r, target, ok in ratio_rows(t):
        if target.endswith(" 99"):  # a diagnostic row, not a target
            target, ok = "(diagnostic)", None
        out.append(f"| {label} | {times} | {'' if r is None else f'{r:.2f}'} | {target} | "
                   f"{'—' if ok is None else ('yes' if ok else '**no**')} |")
    out.append("")
    fl = [(n, counters[n]["variant"]) for n in sorted(t) if "variant" in counters.get(n, {})
          and "1920x1080" in n]
    if fl:
        out.append("The floor, fastest of its variants: " +
                   ", ".join(f"{n.split('/')[1]} {v.replace('/', ' ')}, {threads_of(n)} "
                             f"thread{'' if threads_of(n) == '1' else 's'} ({t[n]:.2f} ms)"
                             for n, v in fl) + "\n")
    resolutions = ["640x360", "1920x1080", "3840x2160"]
    out.append("| resolution | crossover (triangles) | ray-cast ∝ N^b | scanline ∝ N^b | floor ∝ N^b | llvmpipe ∝ N^b |")
    out.append("|---|---|---|---|---|---|")
    for res in resolutions:
        rc, sl = sweep(t, "render:raycast", res), sweep(t, "render:scanline", res)
        fl, gl = sweep(t, "floor", res), sweep(t, "llvmpipe", res)
        c = crossover(rc, sl)
        cs = f"{c:,.0f}" if isinstance(c, float) else (c or "—")
        fits = [fit(s) for s in (rc, sl, fl, gl)]
        out.append(f"| {res} | {cs} | " + " | ".join("—" if f is None else f"{f[0]:.2f}" for f in fits) + " |")
    out.append("")
    # The scanline core against llvmpipe at every point of the sweep (targets: Gouraud ≤ 0.50,
    # Phong ≤ 0.70; Phong at 1080p and 4K).
    out.append("| triangles | " + " | ".join(f"{r} Gouraud" for r in resolutions) + " | " +
               " | ".join(f"{r} Phong" for r in resolutions) + " |")
    out.append("|---" * (1 + 2 * len(resolutions)) + "|")
    counts = sorted(set(x for r in resolutions for x, _ in sweep(t, "render:scanline", r)))
    for n in counts:
        cells = []
        for mode in ["gouraud", "phong"]:
            for r in resolutions:
                sl = dict(sweep(t, "render:scanline", r, mode)).get(n)
                gl = dict(sweep(t, "llvmpipe", r, mode)).get(n)
                cells.append(f"{sl / gl:.2f}" if sl and gl else "—")
        out.append(f"| {n:,} | " + " | ".join(cells) + " |")
    out.append("")
    # Where the scanline core's time goes: its frame split by stage (FrameRenderer::time_stages,
    # medians of five frames timed after the benchmark's own), at each sweep point.
    stage_rows = []
    for mode in ["gouraud", "phong"]:
        for r in resolutions[1:]:
            for n in counts:
                name = next((k for k in counters if re.fullmatch(
                    rf"render/sphere{n}/{mode}/{r}/scanline/threads:2", k)), None)
                c = counters.get(name, {})
                if "trace_ms" not in c:
                    continue
                gl = dict(sweep(t, "llvmpipe", r, mode)).get(n)
                stage_rows.append(
                    f"| {n:,} | {mode} | {r} | {t[name]:.2f} | {c.get('begin_ms', c.get('prepare_ms', 0)):.2f} | "
                    f"{c['trace_ms']:.2f} | {c['shade_ms']:.2f} | {c['resolve_ms']:.2f} | "
                    f"{'—' if not gl else f'{gl:.2f}'} |")
    if stage_rows:
        out.append("| triangles | shading | resolution | scanline frame ms | begin (project, clip, bin) "
                   "| trace (set-up, spans) | shade | resolve | llvmpipe ms |")
        out.append("|---" * 9 + "|")
        out += stage_rows
        out.append("")
    # Growth with pixels: at each triangle count, slope of log time against log pixels.
    pix = {r: int(r.split("x")[0]) * int(r.split("x")[1]) for r in resolutions}
    out.append("| triangles | ray-cast ∝ pixels^a | scanline ∝ pixels^a |")
    out.append("|---|---|---|")
    counts = sorted(set(x for r in resolutions for x, _ in sweep(t, "render:raycast", r)))
    for n in counts:
        row = [f"| {n:,}"]
        for core in ["raycast", "scanline"]:
            pts = [(pix[r], dict(sweep(t, f"render:{core}", r)).get(n)) for r in resolutions]
            pts = [(p, y) for p, y in pts if y]
            f = fit(pts)
            row.append("—" if f is None else f"{f[0]:.2f}")
        out.append(" | ".join(row) + " |")
    out.append("")
    out.append("| setup | ms | per Mtriangle | memory |")
    out.append("|---|---|---|---|")
    for name in sorted(n for n in t if n.startswith(("build/", "prepare/"))):
        c = counters[name]
        tri = c.get("triangles", 0)
        per = f"{t[name] / (tri * 1e-6):.0f} ms" if tri else ""
        mem = c.get("embree_peak_MB") or c.get("prepared_MB")
        memory = f"{mem:.1f} MB ({'Embree peak' if 'embree_peak_MB' in c else 'prepared scene'})" if mem else ""
        out.append(f"| {name} | {t[name]:.1f} | {per} | {memory} |")
    llvm_first = [(n, counters[n].get("first_frame_ms")) for n in sorted(t) if n.startswith("llvmpipe/")]
    if llvm_first:
        out.append("")
        out.append("llvmpipe's first frame (upload, shader compilation, JIT), excluded from its times above: " +
                   ", ".join(f"{n.split('/', 1)[1]} {v:.0f} ms" for n, v in llvm_first if v))
    text = "\n".join(out)
    print(text)
    if args.markdown:
        open(args.markdown, "w").write(text + "\n")
    if args.plot:
        try:
            import matplotlib
            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
        except ImportError:
            print("(no matplotlib: plot skipped)", file=sys.stderr)
            return
        fig, axes = plt.subplots(1, 3, figsize=(15, 4.6), sharey=True)
        for ax, res in zip(axes, resolutions):
            for kind, label, style in [("render:raycast", "ray-cast (Gouraud)", "o-"),
                                       ("render:scanline", "scanline (Gouraud)", "s-"),
                                       ("floor", "Embree visibility floor", "k--"),
                                       ("llvmpipe", "llvmpipe (GL Gouraud)", "^-")]:
                pts = sweep(t, kind, res)
                if pts:
                    ax.loglog([x for x, _ in pts], [y for _, y in pts], style, label=label)
            ax.set_title(f"{res}, 2 threads")
            ax.set_xlabel("triangles (sphere)")
            ax.grid(True, which="both", alpha=0.3)
        axes[0].set_ylabel("frame time (ms)")
        axes[0].legend()
        fig.tight_layout()
        fig.savefig(args.plot, dpi=110)
        print(f"\nplot: {args.plot}")


if __name__ == "__main__":
    main()
