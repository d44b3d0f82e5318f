#!/usr/bin/python3
"""RMS error by factor for one benchmark split, from hmc-eval --benchmark's CSV.

    tools/plot-benchmark.py out/bench/benchmark-test.csv docs/eval/benchmark-test.png [--title T]

One panel per factor (skin type, distance, room, occlusion, bystander, person): each value's
clips as dots, their mean as a bar, the split's mean as a dashed line, and the clip count under
each bar. Needs Debian's python3-matplotlib (run with /usr/bin/python3).
"""
import argparse
import csv
import statistics
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

ROMAN = {"0": "?", "1": "I", "2": "II", "3": "III", "4": "IV", "5": "V", "6": "VI"}
FACTORS = [
    ("skin_type", "skin type (Fitzpatrick)"),
    ("distance_bin", "distance"),
    ("room", "wall behind the person"),
    ("occlusion", "occlusion"),
    ("bystander", "bystander"),
    ("person", "person"),
]


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("csv")
    parser.add_argument("png")
    parser.add_argument("--title", default="benchmark")
    args = parser.parse_args()
    with open(args.csv, newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows:
        sys.exit(f"plot-benchmark.py: {args.csv} has no clips")
    rms = [float(r["rms_m"]) * 100 for r in rows]
    finite = [v for v in rms if v == v]
    overall = statistics.mean(finite) if finite else float("nan")

    fig, axes = plt.subplots(2, 3, figsize=(13, 7.5), sharey=True)
    for ax, (key, label) in zip(axes.flat, FACTORS):
        groups = {}
        for r, v in zip(rows, rms):
            value = ROMAN.get(r[key], r[key]) if key == "skin_type" else r[key]
            groups.setdefault(value or "-", []).append(v)
        if key == "skin_type":
            order = [v for v in ROMAN.values() if v in groups]
        else:
            order = sorted(groups)
        xs = range(len(order))
        means = [statistics.mean([v for v in groups[k] if v == v] or [float("nan")]) for k in order]
        ax.bar(xs, means, color="#9ecae1", edgecolor="#3182bd", width=0.6, label="mean of clips")
        for x, k in zip(xs, order):
            pts = groups[k]
            ax.scatter([x] * len(pts), pts, s=14, color="#08306b", zorder=3,
                       label="one clip" if x == 0 else None)
            ax.annotate(f"n={len(pts)}", (x, 0), textcoords="offset points", xytext=(0, 3),
                        ha="center", fontsize=8, color="#444444")
        ax.axhline(overall, color="#e6550d", linestyle="--", linewidth=1,
                   label=f"split mean {overall:.1f} cm")
        ax.set_xticks(list(xs))
        ax.set_xticklabels(order, rotation=20, ha="right", fontsize=9)
        ax.set_title(label, fontsize=10)
        ax.grid(axis="y", alpha=0.3)
    for ax in axes[:, 0]:
        ax.set_ylabel("RMS error per joint (cm)")
    handles, labels = axes.flat[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", ncol=3, fontsize=9, frameon=False)
    fig.suptitle(f"{args.title}: RMS per joint by factor, {len(rows)} clips", fontsize=12)
    fig.tight_layout(rect=(0, 0.05, 1, 1))
    fig.savefig(args.png, dpi=110)
    print(f"plot-benchmark.py: wrote {args.png}")


if __name__ == "__main__":
    main()
