#!/usr/bin/python3
"""The figures of hmc-eval's study (cues, filters, budgets) from the studies.csv it writes.

    tools/plot-study.py OUT/studies.csv OUT    (hmc-eval runs it after writing the report)

Writes into OUT:
  fig_cues.png     RMS error per cue set (bars, +-1 standard deviation over runs) and the
                   estimator dispersion over the seeded runs (dots)
  fig_filters.png  the same per filter, at equal likelihood evaluations per frame
  fig_budgets.png  RMS error against particles per frame, one line per filter
Rows with no recordings (cells not run yet, another shard's) are left out; a figure with no
rows is not written. Needs Debian's python3-matplotlib (run with /usr/bin/python3).
"""
import argparse
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import FixedLocator, NullLocator  # noqa: E402

BAR = "#9ecae1"
EDGE = "#3182bd"
DOT = "#08306b"


def read_rows(path):
    with open(path, newline="") as f:
        rows = list(csv.DictReader(f))
    out = []
    for r in rows:
        if int(r["recordings"]) == 0:
            continue
        for key in ("rms_m", "rms_sd_m", "dispersion_m"):
            r[key + "_cm"] = 100.0 * float(r[key])
        r["particles"] = int(r["particles"])
        out.append(r)
    return out


def bars(rows, path, title, xlabel):
    """RMS bars with the run-to-run standard deviation and dispersion dots, one per row."""
    if not rows:
        return False
    labels = [r["label"] for r in rows]
    rms = [r["rms_m_cm"] for r in rows]
    sd = [0.0 if math.isnan(v) else v for v in (r["rms_sd_m_cm"] for r in rows)]
    xs = range(len(rows))
    fig, ax = plt.subplots(figsize=(max(6.5, 1.1 * len(rows) + 2.5), 4.8))
    ax.bar(xs, rms, yerr=sd, width=0.6, color=BAR, edgecolor=EDGE, capsize=4,
           error_kw={"ecolor": "#333333", "elinewidth": 1}, label="RMS error, ±1 sd over runs")
    ax.scatter(xs, [r["dispersion_m_cm"] for r in rows], color=DOT, zorder=3, s=30,
               label="dispersion over the seeded runs")
    for x, r in zip(xs, rows):
        if math.isnan(r["rms_m_cm"]):
            ax.annotate("never\nlocked", (x, 0), textcoords="offset points", xytext=(0, 4),
                        ha="center", va="bottom", fontsize=8, color="#aa0000")
    ax.set_xlim(-0.6, len(rows) - 0.4)
    ax.set_xticks(list(xs))
    ax.set_xticklabels(labels, rotation=20 if max(len(s) for s in labels) > 6 else 0,
                       ha="right" if max(len(s) for s in labels) > 6 else "center")
    ax.set_xlabel(xlabel)
    ax.set_ylabel("error per joint (cm)")
    ax.set_ylim(bottom=0)
    ax.grid(axis="y", alpha=0.3)
    ax.set_title(title, fontsize=11)
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.2), ncol=2, fontsize=9, frameon=False)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def budgets(rows, path):
    """RMS error against particles per frame, one line per filter."""
    if not rows:
        return False
    fig, ax = plt.subplots(figsize=(7.5, 4.8))
    filters = []
    for r in rows:
        if r["filter"] not in filters:
            filters.append(r["filter"])
    markers = "osD^v<>p*h"
    for i, f in enumerate(filters):
        pts = sorted((r["particles"], r["rms_m_cm"]) for r in rows if r["filter"] == f)
        pts = [(n, v) for n, v in pts if not math.isnan(v)]
        if pts:
            ax.plot([n for n, _ in pts], [v for _, v in pts], marker=markers[i % len(markers)],
                    linewidth=1.5, label=f)
    budgets_used = sorted({r["particles"] for r in rows})
    if len(budgets_used) > 1 and budgets_used[-1] / max(budgets_used[0], 1) >= 4:
        ax.set_xscale("log")
    ax.xaxis.set_major_locator(FixedLocator(budgets_used))
    ax.xaxis.set_minor_locator(NullLocator())
    ax.set_xticklabels([str(n) for n in budgets_used])
    ax.set_xlabel("likelihood evaluations per frame (filter.budget)")
    ax.set_ylabel("RMS error per joint (cm)")
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    ax.set_title(f"RMS error against the budget (cues {rows[0]['cues']})", fontsize=11)
    ax.legend(title="filter", loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=9,
              frameon=False)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return True


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("csv", help="studies.csv written by hmc-eval")
    parser.add_argument("out_dir", help="where the fig_*.png go")
    args = parser.parse_args()
    rows = read_rows(args.csv)
    by_study = {s: [r for r in rows if r["study"] == s] for s in ("cues", "filters", "budgets")}
    written = []
    cues = by_study["cues"]
    if cues and bars(cues, os.path.join(args.out_dir, "fig_cues.png"),
                     f"Cue sets ({cues[0]['filter']} filter, {cues[0]['particles']} particles)",
                     "cue set"):
        written.append("fig_cues.png")
    filters = by_study["filters"]
    if filters and bars(filters, os.path.join(args.out_dir, "fig_filters.png"),
                        f"Filters (cues {filters[0]['cues']}, {filters[0]['particles']} "
                        "likelihood evaluations per frame)", "filter"):
        written.append("fig_filters.png")
    if budgets(by_study["budgets"], os.path.join(args.out_dir, "fig_budgets.png")):
        written.append("fig_budgets.png")
    if not written:
        sys.exit(f"plot-study.py: {args.csv} has no rows with results")
    print(f"plot-study.py: wrote {', '.join(written)} into {args.out_dir}")


if __name__ == "__main__":
    main()
