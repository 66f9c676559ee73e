#!/usr/bin/env python3
"""scripts/strip.py OUT.png FRAME.png… : the frames side by side, each titled with its file's
frame number (the digits in its name), as docs/scene-format.md shows a sequence. Needs matplotlib."""
import re
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mpimg  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402


def main():
    if len(sys.argv) < 3:
        sys.exit(__doc__)
    out, frames = sys.argv[1], sys.argv[2:]
    fig, axes = plt.subplots(1, len(frames), figsize=(3.2 * len(frames), 1.95), dpi=100)
    for ax, path in zip(axes if len(frames) > 1 else [axes], frames):
        ax.imshow(mpimg.imread(path))
        ax.set_axis_off()
        digits = re.findall(r"\d+", path.rsplit("/", 1)[-1])
        ax.set_title(f"frame {int(digits[-1])}" if digits else path, fontsize=9)
    plt.subplots_adjust(left=0.005, right=0.995, top=0.88, bottom=0.01, wspace=0.03)
    plt.savefig(out)


if __name__ == "__main__":
    main()
