#!/usr/bin/python3
"""The reports of the soak scripts: what tools/soak-live.sh and tools/soak-replay.sh print at
the end and their verdict (exit 0 when every check holds, 1 when one does not).

  soak_report.py live OUT WARMUP_S TRACK_RC
  soak_report.py replay OUT BASELINE_FRAMES FRAMES TRACK_RC

OUT holds samples.csv (one row per sample, see the scripts) and track/summary.json.
"""
import csv
import json
import os
import sys

GROWTH_LIMIT_MIB = 5.0  # issue 28 and 29: resident memory within 5 MB (MiB here) at the end


def read_samples(path):
    return [{k: float(v) for k, v in r.items()} for r in csv.DictReader(open(path))]


def fit_slope(xs, ys):
    """Least-squares slope of ys against xs (0 for fewer than two distinct xs)."""
    n = len(xs)
    if n < 2:
        return 0.0
    mx, my = sum(xs) / n, sum(ys) / n
    var = sum((x - mx) ** 2 for x in xs)
    return sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / var if var else 0.0


def counter_checks(s, rc):
    """The checks both soaks make of hmc-track's exit code and summary.json's counters."""
    fin, proc, drop, fail = (s["frames_in"], s["frames_processed"], s["frames_dropped"],
                             s["frames_failed"])
    src = s.get("source") or {}
    return [
        ("hmc-track exited 0", rc == 0),
        ("frames_in = processed + dropped + failed", fin == proc + drop + fail),
        ("the source delivered frames_in", src.get("frames_out") == fin),
        ("frames were processed", proc > 0),
    ]


def print_counters(s):
    src = s.get("source") or {}
    print(f"  frames in {s['frames_in']}, processed {s['frames_processed']}, dropped "
          f"{s['frames_dropped']}, failed {s['frames_failed']}, damaged {s.get('frames_damaged')}; "
          f"source out {src.get('frames_out')}, source dropped {src.get('frames_dropped')}, "
          f"reconnects {src.get('reconnects')}; fps {s['fps']:.1f} over {s['wall_s']:.0f} s")


def print_latency(s):
    """Capture-to-estimate latency over the whole run and each stage's share of it."""
    lat = s["latency_ms"]
    print(f"  capture->estimate latency, ms: p50 {lat['p50']:.1f}, p95 {lat['p95']:.1f}, "
          f"p99 {lat['p99']:.1f}, max {lat['max']:.1f}; frames dropped by the gate "
          f"{s['frames_dropped']} of {s['frames_in']}")
    stages = sorted(s.get("stages_ms", {}).items(), key=lambda kv: -kv[1]["p99"])
    print("  per-stage budget, ms (largest p99 first; stages overlap, so they do not add up; "
          "source includes the wait for the cameras' next pair, before the latency starts):")
    print(f"    {'stage':<14} {'p50':>7} {'p95':>7} {'p99':>7} {'frames':>9}")
    for name, st in stages:
        print(f"    {name:<14} {st['p50']:7.2f} {st['p95']:7.2f} {st['p99']:7.2f} {st['count']:9d}")


def verdict(name, checks):
    for label, ok in checks:
        print(f"  {'ok  ' if ok else 'FAIL'} {label}")
    bad = [label for label, ok in checks if not ok]
    print(f"{name}: {'passed' if not bad else 'FAILED: ' + '; '.join(bad)}")
    return 1 if bad else 0


def live(out, warmup, rc):
    rows = read_samples(f"{out}/samples.csv")
    after = [r for r in rows if r["t_s"] >= warmup]
    if len(after) < 2:
        sys.exit(f"soak-live: too few samples after the {warmup} s warm-up ({len(after)})")
    first, last = after[0], after[-1]
    slope = fit_slope([r["t_s"] for r in after], [r["track_rss_kib"] for r in after])
    s = json.load(open(f"{out}/track/summary.json"))
    grow_mib = (last["track_rss_kib"] - first["track_rss_kib"]) / 1024.0
    print(f"soak: {last['t_s'] / 60:.1f} min live, {len(rows)} samples; after warm-up "
          f"({first['t_s']:.0f} s) to the end:")
    for label, key in (("resident MiB", "track_rss_kib"), ("peak resident MiB", "track_hwm_kib")):
        print(f"  {label}: {first[key] / 1024:.1f} -> {last[key] / 1024:.1f}")
    print(f"  resident fit: {slope * 3600 / 1024:+.2f} MiB/h")
    print(f"  file descriptors: {first['track_fds']:.0f} -> {last['track_fds']:.0f}; "
          f"threads: {first['track_threads']:.0f} -> {last['track_threads']:.0f}")
    print(f"  fake rig resident MiB: {first['rig_rss_kib'] / 1024:.1f} -> "
          f"{last['rig_rss_kib'] / 1024:.1f}, fds {first['rig_fds']:.0f} -> "
          f"{last['rig_fds']:.0f}, threads {first['rig_threads']:.0f} -> {last['rig_threads']:.0f}")
    print_counters(s)
    print_latency(s)
    lat = s["latency_ms"]
    met = lat["p99"] <= 20.0 and s["frames_dropped"] == 0
    print(f"  issue 28's live target (p99 <= 20 ms, no drops): {'met' if met else 'not met'}")
    ptu = s.get("ptu") or {}
    print(f"  ptu: {json.dumps(ptu)}")
    checks = counter_checks(s, rc) + [
        (f"resident memory grew <= {GROWTH_LIMIT_MIB:g} MiB after warm-up",
         grow_mib <= GROWTH_LIMIT_MIB),
        ("same file descriptors", first["track_fds"] == last["track_fds"]),
        ("same threads", first["track_threads"] == last["track_threads"]),
        ("the PTU stayed connected and was steered",
         ptu.get("connected") is True and ptu.get("disconnects") == 0
         and ptu.get("gaze_commands", 0) > 0),
    ]
    return verdict("soak-live", checks)


def replay(out, baseline_frames, frames, rc):
    rows = read_samples(f"{out}/samples.csv")
    after = [r for r in rows if r["frames"] >= baseline_frames]
    if len(after) < 2:
        sys.exit(f"soak-replay: too few samples at or after frame {baseline_frames} "
                 f"({len(after)} of {len(rows)}); sample more often (--every)")
    base, last = after[0], after[-1]
    peak = max(after, key=lambda r: r["rss_kib"])
    slope = fit_slope([r["frames"] for r in after], [r["rss_kib"] for r in after])
    s = json.load(open(f"{out}/track/summary.json"))
    growth_mib = (last["rss_kib"] - base["rss_kib"]) / 1024.0
    print(f"soak-replay: {s['frames_processed']} frames in {s['wall_s'] / 60:.1f} min, "
          f"{len(rows)} samples ({len(after)} from the baseline on)")
    print(f"  baseline resident (frame {base['frames']:.0f}, {base['t_s']:.0f} s): "
          f"{base['rss_kib'] / 1024:.2f} MiB")
    print(f"  final resident (frame {last['frames']:.0f}, {last['t_s']:.0f} s): "
          f"{last['rss_kib'] / 1024:.2f} MiB")
    print(f"  growth: {growth_mib:+.2f} MiB; max {peak['rss_kib'] / 1024:.2f} MiB at frame "
          f"{peak['frames']:.0f}; peak resident (VmHWM) {last['hwm_kib'] / 1024:.2f} MiB")
    print(f"  resident fit: {slope * 1e5 / 1024:+.3f} MiB per 10^5 frames")
    print(f"  file descriptors: {base['fds']:.0f} -> {last['fds']:.0f}; "
          f"threads: {base['threads']:.0f} -> {last['threads']:.0f}")
    print_counters(s)
    lat = s["latency_ms"]
    print(f"  capture->estimate latency, ms: p50 {lat['p50']:.1f}, p99 {lat['p99']:.1f}")
    poses = f"{out}/track/poses.jsonl"
    lines = sum(1 for _ in open(poses, "rb")) if os.path.exists(poses) else -1
    checks = counter_checks(s, rc) + [
        (f"final resident within {GROWTH_LIMIT_MIB:g} MiB of the baseline",
         abs(growth_mib) <= GROWTH_LIMIT_MIB),
        (f"every one of the {frames} frames processed",
         s["frames_in"] == frames and s["frames_processed"] == frames),
        ("one pose per processed frame in poses.jsonl", lines == s["frames_processed"]),
        ("same file descriptors", base["fds"] == last["fds"]),
        ("same threads", base["threads"] == last["threads"]),
    ]
    return verdict("soak-replay", checks)


def main(argv):
    if len(argv) == 5 and argv[1] == "live":
        return live(argv[2], int(argv[3]), int(argv[4]))
    if len(argv) == 6 and argv[1] == "replay":
        return replay(argv[2], int(argv[3]), int(argv[4]), int(argv[5]))
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv))
