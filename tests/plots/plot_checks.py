"""Shared by the plot tests: the readability criterion and a bftsmpc-sim runner.

Readability of a figure (docs/report.md, "Tests"): the figure is "drawn over", not a strip on a
blank page, when
  (a) in its PNG, the rows and the columns holding any non-background pixel (any channel < 0.97)
      are each at least MIN_SPREAD of the image's height and width, and
  (b) its data axes (every visible axes) cover together at least MIN_AXES_AREA of the figure.
The main branch's highway_sensors trajectories.png (equal axes on a 700 m x 12 m road) had
non-background pixels in 16 % of the rows; every figure of plot_run.py has >= 84 % (52 figures of
the shipped scenarios and long_road, seed 1).
"""
import os
import shutil
import subprocess

import matplotlib

matplotlib.use("Agg")
import matplotlib.image as mimage  # noqa: E402

MIN_SPREAD = 0.6
MIN_AXES_AREA = 0.3
BACKGROUND = 0.97


def pixel_spread(png_path):
    """(fraction of rows, fraction of columns) holding a non-background pixel."""
    a = mimage.imread(png_path)[..., :3]
    ink = (a < BACKGROUND).any(axis=2)
    return float(ink.any(axis=1).mean()), float(ink.any(axis=0).mean())


def axes_area_fraction(fig):
    """Of a drawn figure (the constrained layout places the axes when drawing)."""
    total = 0.0
    for ax in fig.axes:
        if not ax.axison:
            continue  # legend columns
        b = ax.get_position()
        total += b.width * b.height
    return total


def readability_problems(fig, png_path):
    """Saves fig to png_path and returns the list of failed criteria (empty: readable)."""
    fig.savefig(png_path, dpi=100)
    area = axes_area_fraction(fig)
    rows, cols = pixel_spread(png_path)
    problems = []
    if rows < MIN_SPREAD:
        problems.append(f"drawn pixels span {rows:.0%} of the height (< {MIN_SPREAD:.0%})")
    if cols < MIN_SPREAD:
        problems.append(f"drawn pixels span {cols:.0%} of the width (< {MIN_SPREAD:.0%})")
    if area < MIN_AXES_AREA:
        problems.append(f"data axes cover {area:.0%} of the figure (< {MIN_AXES_AREA:.0%})")
    return problems, (rows, cols, area)


def fresh_dir(path):
    shutil.rmtree(path, ignore_errors=True)
    os.makedirs(path)
    return path


def run_sim(sim, scenario, method, seed, out_dir):
    """bftsmpc-sim without plots; raises with its output when it fails."""
    cmd = [sim, scenario, "--method", method, "--seed", str(seed), "--out", out_dir, "--no-plots"]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"{' '.join(cmd)} exited {p.returncode}:\n{p.stdout[-2000:]}\n{p.stderr[-2000:]}")
    return out_dir
