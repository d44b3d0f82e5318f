#!/usr/bin/python3
"""Runs a table of bad inputs across the eleven hmc tools and classifies how each one ends.

  tools/bad-inputs.py [--build DIR] [--jobs N] [--timeout S] [--only REGEX] [--keep]

Each case gives a tool bad input (misspelt config keys, a directory for a file, empty,
truncated or garbage files, NaN/inf/overflowing numbers, unwritable outputs, bad ports, ...)
built in a temporary directory from a 3-frame hmc-synth recording, and a regex for what the
error message must name (the file, line, key or option at fault). Each run ends as one of

  clear    exit != 0 by the tool's own choice, and stderr matches the case's regex
  unclear  an error exit, but stderr does not name the culprit
  silent   exit 0 where an error was due
  crash    killed by a signal or exit >= 128 (an abort, a segfault)
  hang     still running after --timeout seconds (killed)

One line per case, then `bad-inputs: N cases, C clear, X crashes, H hangs, S silent, U unclear`.
Exits 1 if any case is not clear, 2 for a usage error or a fixture that cannot be made.

--build DIR   the build tree whose tools/ holds the binaries (default build/release)
--jobs N      cases run at once (default 2)
--timeout S   seconds before a case counts as a hang (default 60)
--only REGEX  run only cases whose "tool name" matches
--known       also run the known findings not fixed yet (KNOWN in this file)
--keep        keep the temporary directory (its path is printed)
hmc-fake-rig gets only inputs it must refuse before serving (no network namespace needed).
"""

import argparse
import concurrent.futures
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile

SRC = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# Findings not fixed yet: run only with --known (each says what happens).
KNOWN = {}
HEADER_SERVED = "t_mono_ns,camera,frame,index,t_device_ns,pan_rad,tilt_rad\n"
GARBAGE = bytes(range(256)) * 4


class Fixture:
    """The temporary directory with the good inputs that cases spoil copies of."""

    def __init__(self, root, tools):
        self.root = root
        self.tools = tools
        self.n = 0

    def path(self, name):
        return os.path.join(self.root, name)

    def write(self, name, content):
        p = self.path(name)
        os.makedirs(os.path.dirname(p), exist_ok=True)
        with open(p, "wb") as f:
            f.write(content if isinstance(content, bytes) else content.encode())
        return p

    def read(self, name):
        with open(self.path(name), "rb") as f:
            return f.read()

    def fresh(self, stem):
        """A new, not yet existing path under the fixture."""
        self.n += 1
        return self.path(f"{stem}-{self.n}")

    def rec(self, name, files=None, remove=(), images=False):
        """A copy of the good recording with `files` (relative path -> bytes/str) replaced and
        `remove` deleted; the image folders are linked unless `images` (then copied)."""
        d = self.path("rec-" + name)
        os.makedirs(d)
        good = self.path("rec")
        for entry in os.listdir(good):
            src = os.path.join(good, entry)
            if os.path.isdir(src):
                if images:
                    shutil.copytree(src, os.path.join(d, entry))
                else:
                    os.symlink(src, os.path.join(d, entry))
            else:
                shutil.copy(src, os.path.join(d, entry))
        for rel in remove:
            p = os.path.join(d, rel)
            if os.path.isdir(p):
                shutil.rmtree(p)
            else:
                os.remove(p)
        for rel, content in (files or {}).items():
            p = os.path.join(d, rel)
            if os.path.isdir(p):
                shutil.rmtree(p)
            elif os.path.lexists(p):
                os.remove(p)
            if content is None:
                os.makedirs(p)
                continue
            with open(p, "wb") as f:
                f.write(content if isinstance(content, bytes) else content.encode())
        return d


def run_tool(tool, args, timeout):
    """(outcome, exit code or None, stderr) of one run; a hang's process group is killed."""
    p = subprocess.Popen([tool] + args, stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                         stderr=subprocess.PIPE, start_new_session=True)
    try:
        _, err = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        _, err = p.communicate()
        return "hang", None, err.decode(errors="replace")
    return None, p.returncode, err.decode(errors="replace")


def classify(rc, err, culprit):
    if rc < 0 or rc >= 128:
        return "crash"
    if rc == 0:
        return "silent"
    return "clear" if re.search(culprit, err) else "unclear"


def cases(fx):
    """(tool, name, args, culprit regex) for every bad input."""
    q = re.escape
    out = []
    cfg = fx.path("good.yaml")
    rec = fx.path("rec")
    poses = fx.path("poses.jsonl")
    served = fx.path("served.csv")
    rig = fx.path("rec/rig.yaml")
    proc = "/proc/hmc-bad-inputs/out"  # a directory nobody can create
    default_yaml = fx.read("good.yaml").decode()
    frames = fx.read("rec/frames.csv").decode()
    truth = fx.read("rec/truth.csv").decode()
    rig_text = fx.read("rec/rig.yaml").decode()
    png = fx.read("rec/left/000001.png")
    frame_lines = frames.splitlines(keepends=True)

    def add(tool, name, args, culprit):
        out.append((tool, name, args, culprit))

    # Tracker configs, for every tool that reads one.
    configs = {
        "missing": (fx.path("none.yaml"), q(fx.path("none.yaml"))),
        "directory": (fx.path("cfgdir"), q(fx.path("cfgdir"))),
        "garbage": (fx.write("cfg/garbage.yaml", GARBAGE), q(fx.path("cfg/garbage.yaml"))),
        "truncated": (fx.write("cfg/truncated.yaml", default_yaml[:default_yaml.index(
            "particles:") + 10] + "[1, 2"), q(fx.path("cfg/truncated.yaml"))),
        "misspelt-top-key": (fx.write("cfg/top.yaml", default_yaml.replace("filter:\n",
                                                                            "filtr:\n", 1)),
                             "filtr"),
        "misspelt-key": (fx.write("cfg/key.yaml", default_yaml.replace("particles:", "particels:")),
                         "particels"),
        "duplicate-block": (fx.write("cfg/dup.yaml", default_yaml + "\nfilter:\n  particles: 9\n"),
                            "filter"),
        "nan": (fx.write("cfg/nan.yaml", default_yaml.replace("prior_distance_m: 2.5",
                                                              "prior_distance_m: .nan")),
                "prior_distance_m"),
        "inf": (fx.write("cfg/inf.yaml", default_yaml.replace("prior_distance_m: 2.5",
                                                              "prior_distance_m: .inf")),
                "prior_distance_m"),
        "overflow": (fx.write("cfg/overflow.yaml", default_yaml.replace(
            "particles: 800", "particles: 99999999999999999999")), "particles"),
        "wrong-type": (fx.write("cfg/type.yaml", default_yaml.replace("particles: 800",
                                                                      "particles: many")),
                       "particles"),
        "deep": (fx.write("cfg/deep.yaml", "run: " + "[" * 5000 + "]" * 5000 + "\n"),
                 q(fx.path("cfg/deep.yaml"))),
        "not-a-map": (fx.write("cfg/list.yaml", "- 1\n- 2\n"), q(fx.path("cfg/list.yaml"))),
    }
    os.makedirs(fx.path("cfgdir"))
    sets = {
        "set-misspelt": ("filter.particels=3", "particels"),
        "set-bad-value": ("filter.particles=abc", "particles"),
        "set-no-equals": ("filter.particles", r"filter\.particles"),
        "set-nan": ("init.prior_distance_m=nan", "prior_distance_m"),
        "set-unknown-block": ("nosuch.key=1", "nosuch"),
    }

    # hmc-track
    track = lambda args: ["--max-frames", "2"] + args
    for name, (path, culprit) in configs.items():
        add("hmc-track", "config-" + name,
            track(["--config", path, "--replay", rec, "--out", fx.fresh("out")]), culprit)
    for name, (s, culprit) in sets.items():
        add("hmc-track", name,
            track(["--config", cfg, "--set", s, "--replay", rec, "--out", fx.fresh("out")]),
            culprit)

    def track_rec(name, culprit, **kw):
        d = fx.rec("track-" + name, **kw)
        add("hmc-track", name, track(["--config", cfg, "--replay", d, "--out", fx.fresh("out")]),
            culprit)

    fcsv = "frames.csv"
    track_rec("frames-missing", fcsv, remove=["frames.csv"])
    track_rec("frames-empty", fcsv, files={fcsv: ""})
    track_rec("frames-header-only", fcsv, files={fcsv: frame_lines[0]})
    track_rec("frames-garbage", fcsv, files={fcsv: GARBAGE})
    track_rec("frames-directory", fcsv, files={fcsv: None})
    track_rec("frames-truncated-row", r"frames\.csv:4", files={fcsv: frames[:-20]})
    track_rec("frames-bad-header", r"frames\.csv:1", files={fcsv: "seq,t\n" + "".join(
        frame_lines[1:])})
    track_rec("frames-time-text", r"frames\.csv:2",
              files={fcsv: frames.replace("\n0,0,0,", "\n0,zero,0,", 1)})
    track_rec("frames-time-overflow", r"frames\.csv:2",
              files={fcsv: frames.replace("\n0,0,0,", "\n0,99999999999999999999,0,", 1)})
    track_rec("frames-pan-nan", r"frames\.csv:2",
              files={fcsv: frames.replace("\n0,0,0,0,0,", "\n0,0,0,nan,0,", 1)})
    track_rec("frames-pan-huge", r"frames\.csv:2",
              files={fcsv: frames.replace("\n0,0,0,0,0,", "\n0,0,0,1e300,0,", 1)})
    track_rec("frames-right-5s-late", r"frames\.csv:2",
              files={fcsv: frames.replace("\n0,0,0,", "\n0,0,5000000000,", 1)})
    track_rec("frames-time-backwards", r"frames\.csv:3",
              files={fcsv: frames.replace("\n1,33333333,33333333,", "\n1,-33333333,-33333333,")})
    track_rec("frames-seq-repeated", r"frames\.csv:3",
              files={fcsv: frames.replace("\n1,33333333,", "\n0,33333333,")})
    track_rec("frames-image-outside", r"etc/passwd is neither a PNG",
              files={fcsv: frames.replace("left/000000.png", "../../../etc/passwd")})
    track_rec("frames-too-few-fields", r"frames\.csv:2",
              files={fcsv: frames.replace(",right/000000.png", "")})
    track_rec("image-missing", r"000001\.png", remove=["left/000001.png"], images=True)
    track_rec("image-garbage", r"000001\.png", files={"left/000001.png": GARBAGE}, images=True)
    track_rec("image-empty", r"000001\.png", files={"left/000001.png": b""}, images=True)
    track_rec("image-truncated", r"000001\.png", files={"left/000001.png": png[:len(png) // 2]},
              images=True)
    track_rec("image-directory", r"000001\.png", files={"left/000001.png": None}, images=True)
    track_rec("image-other-size", r"000001\.png", files={"right/000001.png": fx.read(
        "small.png")}, images=True)
    track_rec("rig-missing", r"rig\.yaml", remove=["rig.yaml"])
    track_rec("rig-empty", r"rig\.yaml", files={"rig.yaml": ""})
    track_rec("rig-garbage", r"rig\.yaml", files={"rig.yaml": GARBAGE})
    track_rec("rig-misspelt-key", "heigth", files={"rig.yaml": rig_text.replace("height", "heigth",
                                                                                1)})
    track_rec("rig-K-nan", r"rig\.yaml.*K", files={"rig.yaml": rig_text.replace("554.256258422",
                                                                                ".nan", 1)})
    track_rec("rig-D-huge", r"rig\.yaml.*D", files={"rig.yaml": rig_text.replace("-0.12,",
                                                                                 "1e30,", 1)})
    track_rec("rig-width-negative", "width", files={"rig.yaml": rig_text.replace("width: 640",
                                                                                 "width: -640", 1)})
    track_rec("rig-K-short", r"rig\.yaml.*K", files={"rig.yaml": rig_text.replace(
        ", 0, 0, 1]", "]", 1)})
    track_rec("rig-R-not-rotation", r"rig\.yaml.*R", files={"rig.yaml": rig_text.replace(
        "R: [0.999992000011", "R: [7", 1)})
    afile = fx.write("a-file.txt", "x\n")
    for name, flag, value, culprit in [
        ("out-unwritable", "--out", proc, q(proc)),
        ("out-is-a-file", "--out", afile, q(afile)),
        ("trace-unwritable", "--trace", proc + ".json", q(proc)),
        ("overlay-unwritable", "--overlay", proc + ".avi", q(proc)),
        ("record-unwritable", "--record", proc, q(proc)),
        ("record-existing", "--record", rec, q(rec)),
        ("publish-port-too-big", "--publish", "udp://127.0.0.1:99999", "99999"),
        ("publish-port-zero", "--publish", "udp://127.0.0.1:0", "port"),
        ("publish-scheme", "--publish", "tcp://127.0.0.1:5000", "udp://"),
        ("publish-bad-host", "--publish", "udp://no.such.host.invalid:5000", "no.such.host"),
        ("publish-no-port", "--publish", "udp://127.0.0.1", "HOST:PORT"),
        ("http-port-too-big", "--http", "99999", "99999"),
        ("http-not-a-port", "--http", "eighty", "eighty"),
        ("http-bad-host", "--http", "no.such.host.invalid:8080", "no.such.host"),
        ("filter-unknown", "--filter", "nosuch", "nosuch"),
        ("cues-unknown", "--cues", "ed,zz", "zz"),
        ("cues-empty", "--cues", "", "--cues"),
        ("filter-empty", "--filter", "", "--filter"),
        ("particles-one", "--particles", "1", "--particles"),
        ("seed-fraction", "--seed", "1e3", "--seed"),
        ("threads-negative", "--threads", "-1", "--threads"),
    ]:
        out_dir = fx.fresh("out")
        args = ["--config", cfg, "--replay", rec, flag, value]
        if flag != "--out":
            args += ["--out", out_dir]
        add("hmc-track", name, track(args), culprit)
    add("hmc-track", "live-without-rig",
        ["--config", cfg, "--live", "--out", fx.fresh("out")], "--rig")
    add("hmc-track", "live-rig-missing",
        ["--config", cfg, "--live", "--rig", fx.path("none-rig.yaml"), "--out", fx.fresh("out")],
        q(fx.path("none-rig.yaml")))
    add("hmc-track", "live-rig-without-sources",
        ["--config", cfg, "--live", "--rig", rig, "--out", fx.fresh("out")], r"rig\.yaml.*source")
    add("hmc-track", "no-input", ["--config", cfg, "--out", fx.fresh("out")], "--replay")

    # hmc-eval: on one recording, the smallest study, so a silent acceptance ends soon.
    small_study = ["--runs", "1", "--frames", "1", "--filters", "sir", "--budgets", "100",
                   "--budget-filters", "sir", "--cue-set", "ed"]

    def eval_rec(name, culprit, **kw):
        d = fx.rec("eval-" + name, **kw)
        add("hmc-eval", name, ["--config", cfg, d, "--out", fx.fresh("eval")] + small_study,
            culprit)

    tcsv = "truth.csv"
    truth_lines = truth.splitlines(keepends=True)
    nan_truth = truth_lines[0] + "".join(
        ",".join([ln.split(",")[0]] + ["nan"] * (len(ln.split(",")) - 1)) + "\n"
        for ln in truth_lines[1:])
    nan_truth_row1 = "".join(nan_truth.splitlines(keepends=True)[2] if i == 2 else ln
                             for i, ln in enumerate(truth_lines))
    huge_truth = truth.replace(truth_lines[1].split(",")[1], "1e300", 1)
    shifted_truth = truth_lines[0] + "".join(
        str(int(ln.split(",")[0]) + 1000) + ln[ln.index(","):] for ln in truth_lines[1:])
    eval_rec("truth-missing", r"truth\.csv", remove=[tcsv])
    eval_rec("truth-empty", r"truth\.csv", files={tcsv: ""})
    eval_rec("truth-garbage", r"truth\.csv", files={tcsv: GARBAGE})
    eval_rec("truth-all-nan", r"truth\.csv: no finite truth rows", files={tcsv: nan_truth})
    eval_rec("truth-huge", r"truth\.csv:2", files={tcsv: huge_truth})
    eval_rec("truth-shifted", r"truth\.csv", files={tcsv: shifted_truth})
    eval_rec("truth-truncated-row", r"truth\.csv:4", files={tcsv: truth[:-30]})
    eval_rec("truth-directory", r"truth\.csv", files={tcsv: None})
    eval_rec("truth-bad-header", r"truth\.csv:1", files={tcsv: "seq,head\n" + "".join(
        truth_lines[1:])})
    eval_rec("frames-missing", r"frames\.csv", remove=["frames.csv"])
    for name in ["missing", "directory", "misspelt-key", "nan", "duplicate-block"]:
        path, culprit = configs[name]
        add("hmc-eval", "config-" + name,
            ["--config", path, rec, "--out", fx.fresh("eval")] + small_study, culprit)
    add("hmc-eval", "set-misspelt",
        ["--config", cfg, rec, "--out", fx.fresh("eval"), "--set", "filter.particels=3"] +
        small_study, "particels")
    add("hmc-eval", "recording-missing",
        ["--config", cfg, fx.path("no-rec"), "--out", fx.fresh("eval")] + small_study,
        q(fx.path("no-rec")))
    add("hmc-eval", "out-unwritable", ["--config", cfg, rec, "--out", proc] + small_study, q(proc))
    add("hmc-eval", "out-is-a-file", ["--config", cfg, rec, "--out", afile] + small_study,
        q(afile))
    for name, flag, value, culprit in [
        ("benchmark-unknown", "--benchmark", "nosuch", "nosuch"),
        ("shard-out-of-range", "--shard", "3/2", "--shard"),
        ("shard-text", "--shard", "x", "--shard"),
        ("shard-zero", "--shard", "0/0", "--shard"),
        ("filters-unknown", "--filters", "nosuch", "nosuch"),
        ("budgets-text", "--budgets", "abc", "abc"),
        ("budgets-zero", "--budgets", "0", "budget"),
        ("cue-set-unknown", "--cue-set", "zz", "zz"),
        ("plot-without-benchmark", "--plot", proc + ".png", "--plot requires --benchmark"),
        ("clips-without-benchmark", "--clips", "2", "--clips requires --benchmark"),
    ]:
        if flag == "--benchmark":
            args = ["--config", cfg, "--benchmark", value, "--out", fx.fresh("eval")]
        else:
            study = list(small_study)
            if flag in study:
                i = study.index(flag)
                del study[i:i + 2]
            args = ["--config", cfg, rec, "--out", fx.fresh("eval"), flag, value] + study
        add("hmc-eval", name, args, culprit)

    # hmc-oracle
    def oracle(name, args, culprit, replay=None):
        add("hmc-oracle", name, ["--config", cfg, "--replay", replay or rec] + args, culprit)

    oracle("replay-missing", [], q(fx.path("no-rec")), replay=fx.path("no-rec"))
    oracle("truth-missing", [], r"truth\.csv", replay=fx.rec("oracle-no-truth", remove=[tcsv]))
    oracle("truth-garbage", [], r"truth\.csv",
           replay=fx.rec("oracle-truth-garbage", files={tcsv: GARBAGE}))
    oracle("truth-all-nan", [], r"truth\.csv: no finite truth rows",
           replay=fx.rec("oracle-truth-nan", files={tcsv: nan_truth}))
    oracle("truth-shifted", [], r"truth\.csv: none of its 3 finite truth rows",
           replay=fx.rec("oracle-truth-shifted", files={tcsv: shifted_truth}))
    poses_text = fx.read("poses.jsonl").decode()
    for name, content, culprit in [
        ("poses-truncated", poses_text[:len(poses_text.splitlines()[0]) // 2], r"\.jsonl:1"),
        ("poses-garbage", GARBAGE, r"\.jsonl"),
        ("poses-empty", "", r"\.jsonl: no pose"),
        ("poses-bad-status", poses_text.replace('"searching"', '"sleeping"', 1), "sleeping"),
        ("poses-joint-missing", poses_text.replace('"head":', '"hed":', 1), r"\.jsonl:1"),
        ("poses-other-recording", poses_text.replace('"seq":0,', '"seq":777,', 1),
         r"\.jsonl:1: seq 777 is not a frame"),
    ]:
        oracle(name, ["--poses", fx.write(f"oracle/{name}.jsonl", content)], culprit)
    oracle("poses-missing", ["--poses", fx.path("none.jsonl")], q(fx.path("none.jsonl")))
    oracle("poses-directory", ["--poses", fx.path("cfgdir")], q(fx.path("cfgdir")))
    oracle("json-unwritable", ["--json", proc + ".json"], q(proc))
    oracle("frames-csv-unwritable", ["--frames-csv", proc + ".csv"], q(proc))
    oracle("dump-dir-unwritable", ["--dump-dir", proc, "--dump-seq", "0"], q(proc))
    oracle("dump-seq-beyond", ["--dump-dir", fx.fresh("dump"), "--dump-seq", "99"],
           "--dump-seq 99: frame 99 is not in")
    oracle("dump-seq-without-dir", ["--dump-seq", "1"], "--dump-seq requires --dump-dir")
    oracle("dump-seq-truth-nan", ["--dump-dir", fx.fresh("dump"), "--dump-seq", "1"],
           "--dump-seq 1: frame 1 has no finite truth",
           replay=fx.rec("oracle-dump-truth-nan", files={tcsv: nan_truth_row1}))
    oracle("set-nan", ["--set", "init.prior_distance_m=nan"], "prior_distance_m")
    for name in ["misspelt-key", "garbage", "truncated"]:
        path, culprit = configs[name]
        add("hmc-oracle", "config-" + name, ["--config", path, "--replay", rec], culprit)

    # hmc-synth
    bvh = fx.read("chain.bvh").decode()

    def synth_bvh(name, content, culprit):
        p = fx.write(f"bvh/{name}.bvh", content)
        add("hmc-synth", "bvh-" + name, ["--motion", p, "--frames", "2", "--out",
                                         fx.fresh("synth")], culprit)

    synth_bvh("empty", "", r"empty\.bvh")
    synth_bvh("garbage", GARBAGE, r"garbage\.bvh")
    synth_bvh("truncated", bvh[:bvh.index("JOINT leg")], r"truncated\.bvh")
    synth_bvh("offset-huge", bvh.replace("OFFSET 0 100 0", "OFFSET 0 1e30 0"),
              r"offset-huge\.bvh:4")
    synth_bvh("offset-nan", bvh.replace("OFFSET 0 100 0", "OFFSET 0 nan 0"), r"offset-nan\.bvh:4")
    synth_bvh("frames-huge", bvh.replace("Frames: 2", "Frames: 100000000"),
              r"frames-huge\.bvh:27.*100000000 frames")
    synth_bvh("frames-negative", bvh.replace("Frames: 2", "Frames: -2"), r"frames-negative\.bvh")
    synth_bvh("frame-time-zero", bvh.replace("Frame Time: 0.04", "Frame Time: 0"),
              r"frame-time-zero\.bvh.*Frame Time")
    synth_bvh("frame-time-nan", bvh.replace("Frame Time: 0.04", "Frame Time: nan"),
              r"frame-time-nan\.bvh.*Frame Time")
    synth_bvh("value-nan", bvh.replace("1 2 3 90", "1 2 nan 90"), r"value-nan\.bvh:29")
    synth_bvh("short-frame", bvh.replace("1 2 3 90 0 0 0 90 0 0 0 0", "1 2 3"),
              r"short-frame\.bvh:2[79]")
    synth_bvh("root-3-channels", bvh.replace(
        "CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation",
        "CHANNELS 3 Zrotation Xrotation Yrotation"), r"root-3-channels\.bvh.*line 5")
    synth_bvh("unknown-channel", bvh.replace("CHANNELS 3 Zrotation Xrotation Yrotation",
                                             "CHANNELS 3 Zrotation Xrotation Wrotation", 1),
              r"unknown-channel\.bvh:9.*Wrotation")
    synth_bvh("no-motion", bvh[:bvh.index("MOTION")], r"no-motion\.bvh")
    proc_bvh = ["--procedural", "wave", "--frames", "2"]
    add("hmc-synth", "motion-missing", ["--motion", fx.path("none.bvh"), "--out",
                                        fx.fresh("synth")], q(fx.path("none.bvh")))
    add("hmc-synth", "motion-directory", ["--motion", fx.path("cfgdir"), "--out",
                                          fx.fresh("synth")], q(fx.path("cfgdir")))
    add("hmc-synth", "procedural-unknown", ["--procedural", "moonwalk", "--out", fx.fresh("synth")],
        "moonwalk")
    for name, args, culprit in [
        ("subject-unknown", ["--subject", "99"], "99"),
        ("scene-unknown", ["--scene", "nosuch"], "nosuch"),
        ("rig-missing", ["--rig", fx.path("none-rig.yaml")], q(fx.path("none-rig.yaml"))),
        ("rig-garbage", ["--rig", fx.write("garbage-rig.yaml", GARBAGE)], r"garbage-rig\.yaml"),
        ("config-misspelt", ["--config", fx.write("synth-cfg.yaml", "placement:\n  distanse_m: 2\n")],
         "distanse_m"),
        ("config-directory", ["--config", fx.path("cfgdir")], q(fx.path("cfgdir"))),
        ("set-misspelt", ["--set", "placement.distanse_m=2"], "distanse_m"),
        ("set-nan", ["--set", "placement.distance_m=nan"], "distance_m"),
        ("skeleton-unknown", ["--skeleton", "nosuch"], "nosuch"),
        ("fps-zero", ["--fps", "0"], "--fps"),
        ("frames-negative", ["--frames", "-1"], "--frames"),
        ("distance-inf", ["--distance", "inf"], "--distance"),
        ("seed-overflow", ["--seed", "99999999999999999999"], "--seed"),
    ]:
        add("hmc-synth", name, proc_bvh + args + ["--out", fx.fresh("synth")], culprit)
    add("hmc-synth", "out-unwritable", proc_bvh + ["--out", proc], q(proc))
    add("hmc-synth", "out-is-a-file", proc_bvh + ["--out", afile], q(afile))
    add("hmc-synth", "out-is-a-recording", proc_bvh + ["--out", rec], q(rec))
    add("hmc-synth", "split-unknown", ["--random-world", "1", "--split", "nosuch", "--out",
                                       fx.fresh("synth")], "nosuch")
    add("hmc-synth", "random-world-text", ["--random-world", "x", "--out", fx.fresh("synth")],
        "--random-world")
    add("hmc-synth", "standard-data-dir-missing",
        ["--standard", "--data-dir", fx.path("no-data"), "--out", fx.fresh("synth")],
        q(fx.path("no-data")))

    # hmc-calib
    out_rig = lambda: os.path.join(fx.fresh("calib"), "rig.yaml")
    os.makedirs(fx.path("empty-dir"))
    garbage_pictures = fx.path("garbage-pictures")
    for side in ("left", "right"):
        fx.write(f"garbage-pictures/{side}01.png", GARBAGE)
    fx.write("calib-list.xml", GARBAGE)
    fx.write("ros-garbage.yaml", GARBAGE)
    for name, args, culprit in [
        ("dir-empty", ["--dir", fx.path("empty-dir"), "--board", "9x6"], q(fx.path("empty-dir"))),
        ("dir-missing", ["--dir", fx.path("no-dir"), "--board", "9x6"], q(fx.path("no-dir"))),
        ("dir-garbage-pictures", ["--dir", garbage_pictures, "--board", "9x6"], r"left01\.png"),
        ("dir-no-boards", ["--left", fx.path("small.png"), "--right", fx.path("small.png"),
                           "--board", "9x6"], "board"),
        ("list-missing", ["--list", fx.path("none.xml"), "--board", "9x6"], q(fx.path("none.xml"))),
        ("list-garbage", ["--list", fx.path("calib-list.xml"), "--board", "9x6"],
         r"calib-list\.xml"),
        ("board-half", ["--dir", fx.path("rec/left"), "--board", "9x"], "--board"),
        ("board-zero", ["--dir", fx.path("rec/left"), "--board", "0x0"], "board"),
        ("board-text", ["--dir", fx.path("rec/left"), "--board", "big"], "big"),
        ("left-no-match", ["--left", fx.path("nomatch*.png"), "--right", fx.path("nomatch*.png"),
                           "--board", "9x6"], "nomatch"),
        ("from-ros-missing", ["--from-ros", fx.path("l.yaml"), fx.path("r.yaml")],
         q(fx.path("l.yaml"))),
        ("from-ros-garbage", ["--from-ros", fx.path("ros-garbage.yaml"),
                              fx.path("ros-garbage.yaml")], r"ros-garbage\.yaml"),
        ("config-misspelt", ["--dir", fx.path("rec/left"), "--config",
                             fx.write("calib-cfg.yaml", "squares: 1\n")], "squares"),
        ("set-misspelt", ["--dir", fx.path("rec/left"), "--set", "squares=1"], "squares"),
        ("mode-unknown", ["--dir", fx.path("rec/left"), "--mode", "nosuch"], "nosuch"),
        ("square-nan", ["--dir", fx.path("rec/left"), "--square", "nan"], "--square"),
    ]:
        add("hmc-calib", name, args + ["--out", out_rig()], culprit)
    ros = [fx.write(f"ros-{side}.yaml", ros_camera_info(side)) for side in ("left", "right")]
    add("hmc-calib", "out-unwritable", ["--from-ros"] + ros + ["--out", proc + ".yaml"], q(proc))

    # hmc-learn-skin
    image = fx.path("rec/left/000000.png")
    mask = fx.path("mask.png")
    skin = lambda: fx.fresh("skin") + ".yaml"
    for name, args, culprit in [
        ("image-missing", ["--images", fx.path("none.png"), "--masks", mask], r"none\.png"),
        ("image-garbage", ["--images", fx.path("garbage.png"), "--masks", mask], r"garbage\.png"),
        ("image-directory", ["--images", fx.path("cfgdir"), "--masks", mask], q(fx.path("cfgdir"))),
        ("mask-garbage", ["--images", image, "--masks", fx.path("garbage.png")], r"garbage\.png"),
        ("mask-other-size", ["--images", image, "--masks", fx.path("small.png")], r"small\.png"),
        ("mask-missing", ["--images", image, "--masks", fx.path("none.png")], r"none\.png"),
        ("masks-fewer", ["--images", image, image, "--masks", mask], "--masks"),
        ("mask-empty", ["--images", image, "--masks", fx.path("black.png")], "skin pixel"),
        ("bins-one", ["--locus", "soriano", "--bins", "1"], "--bins"),
        ("pseudo-count-nan", ["--locus", "soriano", "--pseudo-count", "nan"], "--pseudo-count"),
        ("locus-unknown", ["--locus", "nosuch"], "nosuch"),
        ("locus-and-images", ["--locus", "soriano", "--images", image, "--masks", mask], "--locus"),
        ("nothing", [], "--images"),
    ]:
        add("hmc-learn-skin", name, args + ["--out", skin()], culprit)
    add("hmc-learn-skin", "out-unwritable", ["--locus", "soriano", "--out", proc + ".yaml"],
        q(proc))
    add("hmc-learn-skin", "out-directory", ["--locus", "soriano", "--out", fx.path("cfgdir")],
        q(fx.path("cfgdir")))

    # hmc-score-live
    def score(name, culprit, recording=None, served_log=None, pose_file=None, rig_file=None,
              extra=()):
        add("hmc-score-live", name,
            ["--recording", recording or rec, "--served-log", served_log or served,
             "--poses", pose_file or poses, "--rig", rig_file or rig] + list(extra), culprit)

    score("recording-missing", q(fx.path("no-rec")), recording=fx.path("no-rec"))
    score("truth-missing", r"truth\.csv", recording=fx.rec("score-no-truth", remove=[tcsv]))
    score("truth-garbage", r"truth\.csv",
          recording=fx.rec("score-truth-garbage", files={tcsv: GARBAGE}))
    score("served-missing", q(fx.path("none.csv")), served_log=fx.path("none.csv"))
    served_text = fx.read("served.csv").decode()
    for name, content, culprit in [
        ("served-empty", "", r"\.csv:1"),
        ("served-bad-header", "time,camera\n", r"\.csv:1"),
        ("served-short-line", HEADER_SERVED + "1,0,0\n", r"\.csv:2"),
        ("served-camera-3", HEADER_SERVED + "1,3,0,0,1,0,0\n", r"\.csv:2"),
        ("served-time-overflow", HEADER_SERVED + "99999999999999999999,0,0,0,1,0,0\n", r"\.csv:2"),
        ("served-pan-nan", HEADER_SERVED + "1,0,0,0,1,nan,0\n", r"\.csv:2"),
        ("served-index-beyond", served_text.replace(",0,0,0,", ",0,0,99,", 1), r"served-index-beyond\.csv.*frame 99"),
        ("served-stamps-unrelated", HEADER_SERVED + "-9000000000000000000,0,0,0,9000000000000000000,"
                                                    "0,0\n-8999999999999999999,0,1,1,"
                                                    "9000000000000000001,0,0\n", r"\.csv"),
    ]:
        score(name, culprit, served_log=fx.write(f"score/{name}.csv", content))
    score("poses-truncated", r"\.jsonl:1", pose_file=fx.write(
        "score/truncated.jsonl", poses_text[:len(poses_text.splitlines()[0]) // 2]))
    score("poses-garbage", r"\.jsonl", pose_file=fx.write("score/garbage.jsonl", GARBAGE))
    score("poses-missing", q(fx.path("none.jsonl")), pose_file=fx.path("none.jsonl"))
    score("rig-missing", q(fx.path("none-rig.yaml")), rig_file=fx.path("none-rig.yaml"))
    score("rig-garbage", r"garbage-rig\.yaml", rig_file=fx.path("garbage-rig.yaml"))
    score("json-unwritable", q(proc), extra=["--json", proc + ".json"])

    # hmc-ptu: no unit anywhere; what it must refuse before or at opening the port.
    for name, args, culprit in [
        ("port-missing", ["--port", fx.path("ttyNONE"), "status"], q(fx.path("ttyNONE"))),
        ("port-directory", ["--port", fx.path("cfgdir"), "status"], q(fx.path("cfgdir"))),
        ("port-not-a-tty", ["--port", afile, "status"], q(afile)),
        ("port-dev-null", ["--port", "/dev/null", "status"], "/dev/null"),
        ("baud-odd", ["--port", "/dev/null", "--baud", "12345", "status"], "12345"),
        ("baud-negative", ["--port", "/dev/null", "--baud", "-9600", "status"], "-9600|--baud"),
        ("timeout-nan", ["--port", "/dev/null", "--timeout", "nan", "status"], "--timeout"),
        ("goto-nan", ["--port", "/dev/null", "goto", "nan", "0"], "nan"),
        ("goto-inf", ["--port", "/dev/null", "goto", "0", "-inf"], "inf"),
        ("goto-text", ["--port", "/dev/null", "goto", "left", "0"], "left"),
        ("goto-one-angle", ["--port", "/dev/null", "goto", "0"], "goto|TILT|tilt"),
        ("speed-nan", ["--port", "/dev/null", "speed", "nan", "1"], "nan"),
        ("no-subcommand", ["--port", "/dev/null"], "subcommand"),
        ("unknown-subcommand", ["--port", "/dev/null", "dance"], "dance"),
    ]:
        add("hmc-ptu", name, args, culprit)

    # hmc-ptu-sim: each of these must stop before it serves.
    for name, args, culprit in [
        ("config-missing", ["--config", fx.path("none.yaml")], q(fx.path("none.yaml"))),
        ("config-garbage", ["--config", fx.path("cfg/garbage.yaml")], r"garbage\.yaml"),
        ("config-misspelt", ["--config", fx.write("ptu-cfg.yaml", "pan_maks: 2000\n")], "pan_maks"),
        ("config-nan", ["--config", fx.write("ptu-nan.yaml", "time_scale: .nan\n")], "time_scale"),
        ("set-nan", ["--set", "pan_max=nan"], "pan_max"),
        ("set-unknown", ["--set", "nosuch=1"], "nosuch"),
        ("set-no-equals", ["--set", "pan_max"], "pan_max"),
        ("link-unwritable", ["--link", proc], q(proc)),
        ("link-in-missing-dir", ["--link", fx.path("no-dir/ttyPTU")], q(fx.path("no-dir"))),
        ("link-existing-file", ["--link", afile], q(afile)),
        ("link-directory", ["--link", fx.path("cfgdir")], q(fx.path("cfgdir"))),
        ("time-scale-zero", ["--time-scale", "0"], "--time-scale"),
    ]:
        add("hmc-ptu-sim", name, args, culprit)

    # hmc-fake-rig: refused before any camera is served (--duration bounds a silent run).
    fake = ["--duration", "2"]
    for name, args, culprit in [
        ("recording-missing", ["--recording", fx.path("no-rec")], q(fx.path("no-rec"))),
        ("recording-without-frames", ["--recording", fx.rec("fake-no-frames",
                                                            remove=["frames.csv"])], r"frames\.csv"),
        ("recording-image-garbage", ["--recording", fx.rec(
            "fake-image", files={"left/000001.png": GARBAGE}, images=True)], r"000001\.png"),
        ("pattern-zero", ["--pattern", "0x0"], "--pattern"),
        ("pattern-text", ["--pattern", "big"], "--pattern|big"),
        ("fps-nan", ["--pattern", "64x48", "--fps", "nan"], "--fps"),
        ("loss-two", ["--pattern", "64x48", "--loss", "2"], "--loss"),
        ("frames-zero", ["--pattern", "64x48", "--frames", "0"], "--frames"),
        ("crop-larger", ["--pattern", "64x48", "--crop", "640x480"], "crop|640x480"),
        ("crop-text", ["--pattern", "64x48", "--crop", "half"], "crop|half"),
        ("sync-unknown", ["--pattern", "64x48", "--sync", "nosuch"], "--sync"),
        ("view-unknown", ["--pattern", "64x48", "--view", "nosuch"], "--view"),
        ("left-address-bad", ["--pattern", "64x48", "--left-address", "300.1.2.3"], "300.1.2.3"),
    ]:
        add("hmc-fake-rig", name, fake + args, culprit)

    # hmc-devices
    add("hmc-devices", "positional", ["foo"], "foo")
    add("hmc-devices", "flag-with-value", ["--no-gige=maybe"], "no-gige|maybe")
    add("hmc-devices", "unknown-option", ["--no-such"], "--no-such")
    return out


def make_fixture(fx, synth, track):
    """The good inputs: a recording, a config, a run's poses and a served log."""
    fx.write("good.yaml", open(os.path.join(SRC, "config", "default.yaml"), "rb").read())
    shutil.copy(os.path.join(SRC, "tests", "sim", "data", "chain.bvh"), fx.path("chain.bvh"))
    subprocess.run([synth, "--procedural", "wave", "--frames", "3", "--scene", "plain", "--out",
                    fx.path("rec")], check=True, capture_output=True)
    subprocess.run([track, "--config", fx.path("good.yaml"), "--replay", fx.path("rec"), "--out",
                    fx.path("run")], check=True, capture_output=True)
    shutil.copy(fx.path("run/poses.jsonl"), fx.path("poses.jsonl"))
    # The fills hmc-fake-rig would log serving the recording once from host time 1 s.
    lines = [HEADER_SERVED]
    for k in range(3):
        t = 1_000_000_000 + k * 33_333_333
        lines.append(f"{t},0,{k},{k},{t},0,0\n")
    fx.write("served.csv", "".join(lines))
    fx.write("garbage.png", GARBAGE)
    fx.write("garbage-rig.yaml", GARBAGE)
    # Small PNGs: a 10x10 white mask, and an all-black 640x480 mask (no skin pixel).
    fx.write("small.png", png_gray(10, 10, 255))
    fx.write("black.png", png_gray(640, 480, 0))
    fx.write("mask.png", png_gray(640, 480, 255))


def ros_camera_info(side):
    """A ROS camera_info YAML of a 640x480 camera (what hmc-calib --from-ros reads)."""
    tx = "0" if side == "left" else "-66.5"
    return (f"image_width: 640\nimage_height: 480\ncamera_name: {side}\n"
            "camera_matrix: {rows: 3, cols: 3, data: [554.3, 0, 319.5, 0, 554.3, 239.5, 0, 0, 1]}\n"
            "distortion_model: plumb_bob\n"
            "distortion_coefficients: {rows: 1, cols: 5, data: [0, 0, 0, 0, 0]}\n"
            "rectification_matrix: {rows: 3, cols: 3, data: [1, 0, 0, 0, 1, 0, 0, 0, 1]}\n"
            f"projection_matrix: {{rows: 3, cols: 4, data: [554.3, 0, 319.5, {tx}, 0, 554.3, "
            "239.5, 0, 0, 0, 1, 0]}\n")


def png_gray(w, h, value):
    import struct
    import zlib

    def chunk(kind, data):
        c = struct.pack(">I", len(data)) + kind + data
        return c + struct.pack(">I", zlib.crc32(kind + data) & 0xffffffff)

    raw = b"".join(b"\0" + bytes([value]) * w for _ in range(h))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 0, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--build", default=os.path.join(SRC, "build", "release"))
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--timeout", type=float, default=60.0)
    ap.add_argument("--only", default="")
    ap.add_argument("--keep", action="store_true")
    ap.add_argument("--known", action="store_true")
    a = ap.parse_args()
    tools = os.path.join(os.path.abspath(a.build), "tools")
    if not os.path.isfile(os.path.join(tools, "hmc-track")):
        print(f"bad-inputs: no tools in {tools} (build them, or give --build)", file=sys.stderr)
        return 2
    root = tempfile.mkdtemp(prefix="hmc-bad-inputs-")
    try:
        fx = Fixture(root, tools)
        try:
            make_fixture(fx, os.path.join(tools, "hmc-synth"), os.path.join(tools, "hmc-track"))
            table = cases(fx)
        except (OSError, subprocess.CalledProcessError) as e:
            print(f"bad-inputs: cannot make the fixture in {root}: {e}", file=sys.stderr)
            return 2
        if a.only:
            table = [c for c in table if re.search(a.only, f"{c[0]} {c[1]}")]
        known = [c for c in table if (c[0], c[1]) in KNOWN]
        if not a.known:
            table = [c for c in table if (c[0], c[1]) not in KNOWN]

        def one(case):
            tool, name, args, culprit = case
            outcome, rc, err = run_tool(os.path.join(tools, tool), args, a.timeout)
            return outcome or classify(rc, err, culprit), rc, err

        with concurrent.futures.ThreadPoolExecutor(max_workers=max(1, a.jobs)) as pool:
            results = list(pool.map(one, table))
        counts = dict.fromkeys(["clear", "crash", "hang", "silent", "unclear"], 0)
        for (tool, name, _, culprit), (outcome, rc, err) in zip(table, results):
            counts[outcome] += 1
            line = f"{outcome:8} {tool:15} {name:28} exit {rc if rc is not None else '-'}"
            if outcome != "clear":
                first = next((ln for ln in err.splitlines() if ln.strip()), "(no message)")
                line += f"  want /{culprit}/: {first[:200]}"
            print(line)
        if known and not a.known:
            print(f"bad-inputs: {len(known)} known findings not run (--known runs them): " +
                  "; ".join(f"{t} {n}: {KNOWN[(t, n)]}" for t, n, _, _ in known))
        print(f"bad-inputs: {len(table)} cases, {counts['clear']} clear, {counts['crash']} crashes, "
              f"{counts['hang']} hangs, {counts['silent']} silent, {counts['unclear']} unclear")
        return 0 if counts["clear"] == len(table) else 1
    finally:
        if a.keep:
            print(f"bad-inputs: kept {root}")
        else:
            shutil.rmtree(root, ignore_errors=True)


if __name__ == "__main__":
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    sys.exit(main())
