#include "pipeline/runtime/run_summary.h"

#include <fmt/format.h>

#include <fstream>
#include <stdexcept>

namespace hmc::pipeline {

Percentiles Percentiles::of(const DurationHistogram& h) {
  return Percentiles{h.percentile_ms(50), h.percentile_ms(95), h.percentile_ms(99),
                     h.max_ns() * 1e-6, h.count()};
}

void fill_stages(const Profiler& profiler, RunSummary& summary) {
  summary.stages.clear();
  for (int i = 0; i < kStageCount; ++i) {
    if (profiler.stage(i).count() == 0) continue;
    summary.stages.push_back({kStageNames[i], Percentiles::of(profiler.stage(i))});
  }
}

namespace {

// A figure over no samples is unknown, not 0: null in JSON, "-" in the table.
nlohmann::json metres_or_null(double m, int64_t samples) {
  return samples > 0 ? nlohmann::json(m) : nlohmann::json(nullptr);
}

std::string cm_or_dash(double m, int64_t samples) {
  return samples > 0 ? fmt::format("{:>8.1f}", m * 100) : fmt::format("{:>8}", "-");
}

/// Joints scored at least once; the means are over these.
int64_t scored_joints(const RmsReport& r) {
  int64_t n = 0;
  for (const JointError& e : r.joints) n += e.frames > 0 ? 1 : 0;
  return n;
}

nlohmann::json percentiles_json(const Percentiles& p, bool with_max) {
  nlohmann::json j{{"p50", p.p50_ms}, {"p95", p.p95_ms}, {"p99", p.p99_ms}};
  if (with_max) {
    j["max"] = p.max_ms;
  } else {
    j["count"] = p.count;
  }
  return j;
}

}  // namespace

nlohmann::json to_json(const RunSummary& s) {
  nlohmann::json j;
  j["frames_in"] = s.frames_in;
  j["frames_processed"] = s.frames_processed;
  j["frames_dropped"] = s.frames_dropped;
  j["frames_failed"] = s.frames_failed;
  j["frames_damaged"] = s.frames_damaged;
  j["wall_s"] = s.wall_s;
  j["fps"] = s.fps;
  j["latency_ms"] = percentiles_json(s.latency, true);
  nlohmann::json stages = nlohmann::json::object();
  for (const StageSummary& st : s.stages) stages[st.name] = percentiles_json(st.ms, false);
  j["stages_ms"] = stages;
  j["filter"] = s.filter;
  j["particles"] = s.particles;
  j["cues"] = s.cues;
  j["threads"] = s.threads;
  j["seed"] = s.seed;
  j["mode"] = s.mode;
  j["input"] = s.input;
  j["interrupted"] = s.interrupted;
  if (s.rms) {
    const RmsReport& r = *s.rms;
    nlohmann::json joints = nlohmann::json::object();
    for (int k = 0; k < model::kJointCount; ++k) {
      const JointError& e = r.joints[k];
      joints[std::string(model::kJointNames[k])] = {
          {"rms_m", metres_or_null(e.rms_m, e.frames)},
          {"x_m", metres_or_null(e.axis_rms_m[0], e.frames)},
          {"y_m", metres_or_null(e.axis_rms_m[1], e.frames)},
          {"z_m", metres_or_null(e.axis_rms_m[2], e.frames)},
          {"frames", e.frames}};
    }
    const int64_t scored = scored_joints(r);
    j["rms"] = {{"frames", r.frames},
                {"mean_m", metres_or_null(r.mean_rms_m, scored)},
                {"x_m", metres_or_null(r.mean_axis_rms_m[0], scored)},
                {"y_m", metres_or_null(r.mean_axis_rms_m[1], scored)},
                {"z_m", metres_or_null(r.mean_axis_rms_m[2], scored)},
                {"joints", joints}};
  } else {
    j["rms"] = nullptr;
  }
  return j;
}

std::string format_table(const RunSummary& s) {
  std::string t;
  auto out = std::back_inserter(t);
  fmt::format_to(out, "hmc-track {} on {}\n", s.mode, s.input);
  fmt::format_to(out, "  filter {} x {} particles, cues {}, {} threads, seed {}{}\n", s.filter,
                 s.particles, s.cues, s.threads, s.seed, s.interrupted ? " (interrupted)" : "");
  fmt::format_to(out, "  frames  in {}  processed {}  dropped {}  failed {}  damaged {}\n",
                 s.frames_in, s.frames_processed, s.frames_dropped, s.frames_failed,
                 s.frames_damaged);
  fmt::format_to(out, "  fps     {:.1f}  ({:.2f} s)\n", s.fps, s.wall_s);
  fmt::format_to(out, "  {:<22} {:>8} {:>8} {:>8}\n", "latency / stage [ms]", "p50", "p95", "p99");
  fmt::format_to(out, "  {:<22} {:>8.2f} {:>8.2f} {:>8.2f}\n", "capture->estimate",
                 s.latency.p50_ms, s.latency.p95_ms, s.latency.p99_ms);
  for (const StageSummary& st : s.stages) {
    fmt::format_to(out, "  {:<22} {:>8.2f} {:>8.2f} {:>8.2f}\n", st.name, st.ms.p50_ms,
                   st.ms.p95_ms, st.ms.p99_ms);
  }
  if (s.rms && scored_joints(*s.rms) == 0) {
    // Printing 0.0 cm here would read as a perfect score.
    fmt::format_to(out,
                   "  RMS error: truth.csv scored no joint in {} frames (its seq column matches "
                   "none of the processed frames, or every coordinate there is NaN)\n",
                   s.rms->frames);
  } else if (s.rms) {
    const RmsReport& r = *s.rms;
    fmt::format_to(out, "  {:<22} {:>8} {:>8} {:>8} {:>8}   ({} frames with truth)\n",
                   "RMS error [cm]", "3D", "X", "Y", "Z", r.frames);
    for (int k = 0; k < model::kJointCount; ++k) {
      const JointError& e = r.joints[k];
      fmt::format_to(out, "  {:<22} {} {} {} {}\n", model::kJointNames[k],
                     cm_or_dash(e.rms_m, e.frames), cm_or_dash(e.axis_rms_m[0], e.frames),
                     cm_or_dash(e.axis_rms_m[1], e.frames), cm_or_dash(e.axis_rms_m[2], e.frames));
    }
    fmt::format_to(out, "  {:<22} {:>8.1f} {:>8.1f} {:>8.1f} {:>8.1f}\n", "mean",
                   r.mean_rms_m * 100, r.mean_axis_rms_m[0] * 100, r.mean_axis_rms_m[1] * 100,
                   r.mean_axis_rms_m[2] * 100);
  } else {
    fmt::format_to(out, "  RMS error: no truth.csv in the input\n");
  }
  return t;
}

void write_summary(const RunSummary& summary, const std::filesystem::path& file) {
  std::ofstream f(file);
  f << to_json(summary).dump(2) << "\n";
  f.close();
  if (!f) {
    throw std::runtime_error("cannot write " + file.string() +
                             "; check that the output directory is writable");
  }
}

}  // namespace hmc::pipeline
