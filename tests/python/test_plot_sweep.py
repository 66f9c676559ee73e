"""bench/plot_sweep.py's error-against-time labels: only the Pareto front's points are labelled,
and no two labels (nor a label and the legend) overlap, however close the points crowd."""
import importlib.util
import itertools
import os

import pytest

matplotlib = pytest.importorskip("matplotlib")
matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

SOURCE = os.environ.get("SHADELAB_SOURCE_DIR", ".")


def plot_sweep():
    spec = importlib.util.spec_from_file_location(
        "plot_sweep", os.path.join(SOURCE, "bench", "plot_sweep.py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def run(core, t, seconds, rmse, spp=1, shading="gouraud"):
    return {"core": core, "shading": shading, "tessellation": t, "spp": spp,
            "seconds": seconds, "rmse": rmse}


@pytest.mark.parametrize("spread", [1.6, 1.02])  # well apart, and crowded within 2 %
def test_only_the_front_is_labelled_and_no_labels_overlap(spread):
    ps = plot_sweep()
    front = [run("scanline", 4 * 2 ** k, 0.004 * spread ** k, 0.08 / spread ** (1.5 * k))
             for k in range(8)]
    behind = [run("raycast", 8, 0.02, 0.05), run("raycast", 64, 0.2, 0.002, spp=4)]
    fig, ax = plt.subplots(figsize=(9, 6))
    for r in front + behind:
        ax.plot([1e3 * r["seconds"]], [r["rmse"]], "o")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.legend(["a point"], loc="lower left")
    fig.tight_layout()
    placed = ps.label_front(fig, ax, front)
    plt.close(fig)
    assert all(r in front for r, _, _ in placed)
    assert {text for _, text, _ in placed} <= {
        f"scanline gouraud t{r['tessellation']} 1spp" for r in front}
    for (_, _, a), (_, _, b) in itertools.combinations(placed, 2):
        assert not a.overlaps(b)
    if spread > 1.5:  # room for every label
        assert len(placed) == len(front)
    else:  # crowded: some left out rather than overlapped, the first always placed
        assert 1 <= len(placed) < len(front) and placed[0][0] is front[0]
