#!/usr/bin/python3
"""Every plot of plots/plot_run.py is readable for one scenario file (tests/plots/plot_checks.py).

    test_plot_layout.py --sim BFTSMPC_SIM --scenario FILE --work DIR
    test_plot_layout.py --negative-control --sim BFTSMPC_SIM --scenario highway_sensors.yaml --work DIR

Runs the scenario with two methods, draws every single-run figure of both and the comparison
figures, and fails naming each figure that is not readable. --negative-control draws the
trajectories with the main branch's rule (equal axes on a 11 x 5 in figure whatever the road) and
fails unless the criterion rejects it: the check can fail.
"""
import argparse
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "..", "..", "plots"))
import plot_checks  # noqa: E402
import plot_run  # noqa: E402
import matplotlib.pyplot as plt  # noqa: E402

METHODS = ("inverse_plausibility", "most_likely")


def negative_control(run, work):
    fig, ax = plt.subplots(figsize=(11, 5))
    ax.set_aspect("equal")
    plot_run.draw_road(ax, run["header"], 100.0)
    plot_run.trajectories_on(ax, run, plot_run.footprint_factor(run))
    ax.set_xlim(-20, 700)
    fig.tight_layout()
    problems, (rows, cols, area) = plot_checks.readability_problems(fig, os.path.join(work, "old_layout.png"))
    plt.close(fig)
    print(f"old layout: rows {rows:.2f}, columns {cols:.2f}, axes area {area:.2f}: {problems or 'accepted'}")
    if not problems:
        print("FAIL: the readability criterion accepted the main branch's strip layout")
        return 1
    print("ok: the criterion rejects the strip layout")
    return 0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--sim", required=True)
    ap.add_argument("--scenario", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--negative-control", action="store_true")
    a = ap.parse_args()
    work = plot_checks.fresh_dir(a.work)
    if a.negative_control:
        run = plot_run.load(plot_checks.run_sim(a.sim, a.scenario, METHODS[0], 1, os.path.join(work, "run")))
        return negative_control(run, work)
    runs = [plot_run.load(plot_checks.run_sim(a.sim, a.scenario, m, 1, os.path.join(work, m))) for m in METHODS]
    figures = [(os.path.join(r["dir"], n), make) for r in runs for n, make in plot_run.single_figures(r).items()]
    figures += [(os.path.join(work, n), make) for n, make in plot_run.compare_figures(runs).items()]
    failed = 0
    for path, make in figures:
        fig = make()
        problems, (rows, cols, area) = plot_checks.readability_problems(fig, path)
        plt.close(fig)
        rel = os.path.relpath(path, work)
        print(f"{'FAIL' if problems else 'ok  '} {rel}: rows {rows:.2f}, columns {cols:.2f}, axes area {area:.2f}"
              + (f" — {'; '.join(problems)}" if problems else ""))
        failed += bool(problems)
    print(f"{len(figures) - failed} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
