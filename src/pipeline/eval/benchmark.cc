#include "pipeline/eval/benchmark.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <stdexcept>

namespace hmc::pipeline {
namespace {

bool finite(const Joints& joints) {
  for (const Eigen::Vector3d& p : joints) {
    if (!p.allFinite()) return false;
  }
  return true;
}

const char* const kRoman[] = {"?", "I", "II", "III", "IV", "V", "VI"};

double mean_of(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}

}  // namespace

double quantile(std::vector<double> values, double q) {
  if (values.empty()) return std::nan("");
  std::sort(values.begin(), values.end());
  const double pos = std::clamp(q, 0.0, 1.0) * static_cast<double>(values.size() - 1);
  const std::size_t lo = static_cast<std::size_t>(std::floor(pos));
  const std::size_t hi = std::min(lo + 1, values.size() - 1);
  return values[lo] + (pos - static_cast<double>(lo)) * (values[hi] - values[lo]);
}

std::string distance_group(double distance_m) {
  if (distance_m < 2.0) return "1.2-2 m";
  if (distance_m < 3.0) return "2-3 m";
  return "3-4 m";
}

void mark_out_of_view(const model::StereoCalibration& calib,
                      const std::function<std::pair<double, double>(int64_t)>& pan_tilt_rad,
                      RunResult& run) {
  const Eigen::Matrix3d& K = calib.left.K;
  for (FrameResult& f : run.frames) {
    if (!f.has_truth) continue;
    Eigen::Isometry3d T_W_cam = Eigen::Isometry3d::Identity();
    if (calib.ptu) {
      const auto [pan, tilt] = pan_tilt_rad(f.seq);
      T_W_cam = calib.ptu->T_W_cam(pan, tilt);
    }
    const Eigen::Isometry3d T_cam_W = T_W_cam.inverse();
    const auto visible = [&](const Eigen::Vector3d& p_W) {
      const Eigen::Vector3d p = T_cam_W * p_W;
      if (!(p.z() > 0.3)) return false;
      const double u = K(0, 0) * p.x() / p.z() + K(0, 2), v = K(1, 1) * p.y() / p.z() + K(1, 2);
      return u >= 0.0 && v >= 0.0 && u < calib.left.width && v < calib.left.height;
    };
    const Eigen::Vector3d shoulders = 0.5 * (f.truth[1] + f.truth[4]);  // kJointNames order
    f.in_view = visible(f.truth[0]) && visible(shoulders);
  }
}

ClipScore score_clip(const RunResult& run, const std::string& name, const ClipFactors& factors) {
  ClipScore s;
  s.name = name;
  s.factors = factors;
  std::array<double, kJointCount> sq{};
  std::vector<double> errors;
  for (std::size_t i = 0; i < run.frames.size(); ++i) {
    const FrameResult& f = run.frames[i];
    const bool tracking = f.status == pf::TrackStatus::kTracking;
    if (tracking) {
      ++s.tracking_frames;
      if (s.frames_to_lock < 0) s.frames_to_lock = static_cast<int>(i);
    }
    if (!f.has_truth) continue;
    ++s.frames;
    if (!f.in_view) {
      ++s.out_of_view_frames;
      if (tracking) ++s.false_confident_frames;
      continue;
    }
    if (!finite(f.estimate)) {
      ++s.gross_frames;
      if (tracking) ++s.false_confident_frames;
      continue;
    }
    double frame_error = 0;
    for (int j = 0; j < kJointCount; ++j) {
      const double e = (f.estimate[j] - f.truth[j]).norm();
      sq[j] += e * e;
      frame_error += e;
    }
    frame_error /= kJointCount;
    errors.push_back(frame_error);
    if (frame_error > kGrossErrorM) {
      ++s.gross_frames;
      if (tracking) ++s.false_confident_frames;
    }
  }
  if (s.frames == 0) {
    throw std::invalid_argument("score_clip: no frame of " + name +
                                " has ground truth; benchmark clips come with truth.csv");
  }
  s.estimated_frames = static_cast<int>(errors.size());
  if (!errors.empty()) {
    double rms = 0;
    for (int j = 0; j < kJointCount; ++j) rms += std::sqrt(sq[j] / errors.size());
    s.rms_m = rms / kJointCount;
    s.median_m = quantile(errors, 0.5);
    s.p90_m = quantile(errors, 0.9);
  } else {
    s.rms_m = s.median_m = s.p90_m = std::nan("");
  }
  return s;
}

ClipScore merge_runs(const std::vector<ClipScore>& runs) {
  if (runs.empty()) throw std::invalid_argument("merge_runs: no runs");
  ClipScore m = runs.front();
  if (runs.size() == 1) return m;
  std::vector<double> rms, median, p90, lock;
  m.frames = m.estimated_frames = m.gross_frames = m.false_confident_frames = m.tracking_frames =
      m.out_of_view_frames = 0;
  for (const ClipScore& r : runs) {
    rms.push_back(r.rms_m);
    median.push_back(r.median_m);
    p90.push_back(r.p90_m);
    if (r.frames_to_lock >= 0) lock.push_back(r.frames_to_lock);
    m.frames += r.frames;
    m.out_of_view_frames += r.out_of_view_frames;
    m.estimated_frames += r.estimated_frames;
    m.gross_frames += r.gross_frames;
    m.false_confident_frames += r.false_confident_frames;
    m.tracking_frames += r.tracking_frames;
  }
  m.rms_m = mean_of(rms);
  m.median_m = mean_of(median);
  m.p90_m = mean_of(p90);
  m.frames_to_lock = lock.empty() ? -1 : static_cast<int>(std::lround(mean_of(lock)));
  return m;
}

BenchmarkSummary summarize(const std::vector<ClipScore>& clips) {
  if (clips.empty()) throw std::invalid_argument("summarize: no clips");
  BenchmarkSummary s;
  s.clips = static_cast<int>(clips.size());
  std::vector<double> rms, lock;
  long frames = 0, out_of_view = 0, gross = 0, fc = 0;
  for (const ClipScore& c : clips) {
    if (std::isfinite(c.rms_m)) rms.push_back(c.rms_m);
    frames += c.frames;
    out_of_view += c.out_of_view_frames;
    gross += c.gross_frames;
    fc += c.false_confident_frames;
    if (c.frames_to_lock >= 0) {
      lock.push_back(c.frames_to_lock);
    } else {
      ++s.never_locked;
    }
  }
  s.rms_mean_m = rms.empty() ? std::nan("") : mean_of(rms);
  s.rms_median_m = quantile(rms, 0.5);
  s.rms_p90_m = quantile(rms, 0.9);
  s.gross_share = frames > out_of_view ? double(gross) / (frames - out_of_view) : 0.0;
  s.false_confident_share = frames > 0 ? double(fc) / frames : 0.0;
  s.out_of_view_share = frames > 0 ? double(out_of_view) / frames : 0.0;
  s.frames_to_lock_mean = lock.empty() ? -1.0 : mean_of(lock);

  // The breakdown, in a fixed order of factors and sorted values.
  using Key = std::function<std::string(const ClipScore&)>;
  const std::vector<std::pair<std::string, Key>> factors = {
      {"skin type",
       [](const ClipScore& c) {
         return std::string(kRoman[std::clamp(c.factors.skin_type, 0, 6)]);
       }},
      {"distance", [](const ClipScore& c) { return distance_group(c.factors.distance_m); }},
      {"room", [](const ClipScore& c) { return c.factors.room; }},
      {"occlusion", [](const ClipScore& c) { return c.factors.occlusion; }},
      {"bystander", [](const ClipScore& c) { return c.factors.bystander; }},
      {"person", [](const ClipScore& c) { return c.factors.person; }},
  };
  const auto group_of = [](const std::string& factor, const std::string& value,
                           const std::vector<const ClipScore*>& members) {
    GroupScore g;
    g.factor = factor;
    g.value = value.empty() ? "-" : value;
    std::vector<double> r;
    long frames = 0, out_of_view = 0, gross = 0, fc = 0;
    for (const ClipScore* c : members) {
      if (std::isfinite(c->rms_m)) r.push_back(c->rms_m);
      frames += c->frames;
      out_of_view += c->out_of_view_frames;
      gross += c->gross_frames;
      fc += c->false_confident_frames;
    }
    g.clips = static_cast<int>(members.size());
    g.rms_mean_m = r.empty() ? std::nan("") : mean_of(r);
    g.gross_share = frames > out_of_view ? double(gross) / (frames - out_of_view) : 0.0;
    g.false_confident_share = frames > 0 ? double(fc) / frames : 0.0;
    return g;
  };
  for (const auto& [factor, key] : factors) {
    std::map<std::string, std::vector<const ClipScore*>> groups;
    for (const ClipScore& c : clips) groups[key(c)].push_back(&c);
    if (factor == "skin type") {
      // By phototype (I..VI), not alphabetically.
      for (const char* value : kRoman) {
        const auto it = groups.find(value);
        if (it != groups.end()) s.groups.push_back(group_of(factor, it->first, it->second));
      }
      continue;
    }
    for (const auto& [value, members] : groups)
      s.groups.push_back(group_of(factor, value, members));
  }
  return s;
}

std::string summary_line(const std::string& split, const BenchmarkSummary& s) {
  return fmt::format(
      "benchmark {}: mean RMS {:.1f} cm, median {:.1f} cm, p90 {:.1f} cm, gross {:.1f} %, "
      "false-confident {:.1f} % over {} clips",
      split, s.rms_mean_m * 100, s.rms_median_m * 100, s.rms_p90_m * 100, s.gross_share * 100,
      s.false_confident_share * 100, s.clips);
}

std::string format_benchmark(const std::string& split, const std::vector<ClipScore>& clips,
                             const BenchmarkSummary& s) {
  std::string out;
  auto add = [&out](const std::string& line) { out += line + "\n"; };
  add(
      fmt::format("{:<12} {:>5} {:>5} {:>4} {:<13} {:<12} {:<9} {:<8} {:>6} {:>7} {:>7} {:>7} "
                  "{:>6} {:>6} {:>5}",
                  "clip", "dist", "skin", "who", "room", "occlusion", "bystander", "frames",
                  "unseen", "rms cm", "med cm", "p90 cm", "gross%", "fconf%", "lock"));
  for (const ClipScore& c : clips) {
    add(fmt::format(
        "{:<12} {:>5.2f} {:>5} {:>4} {:<13} {:<12} {:<9} {:<8} {:>6} {:>7.1f} "
        "{:>7.1f} {:>7.1f} {:>6.1f} {:>6.1f} {:>5}",
        c.name, c.factors.distance_m, kRoman[std::clamp(c.factors.skin_type, 0, 6)],
        c.factors.person == "child" ? "kid" : "ad", c.factors.room, c.factors.occlusion,
        c.factors.bystander, c.frames, c.out_of_view_frames, c.rms_m * 100, c.median_m * 100,
        c.p90_m * 100, c.gross_share() * 100, c.false_confident_share() * 100,
        c.frames_to_lock >= 0 ? std::to_string(c.frames_to_lock) : "never"));
  }
  add("");
  add(
      fmt::format("frames to first lock: mean {:.1f} over the {} clips that locked; {} never "
                  "locked",
                  s.frames_to_lock_mean, s.clips - s.never_locked, s.never_locked));
  add(fmt::format(
      "the person out of view (walked out of the frame): {:.1f} % of frames, not scored for error; "
      "tracking there counts as false confidence",
      s.out_of_view_share * 100));
  add("");
  add(fmt::format("{:<10} {:<13} {:>5} {:>8} {:>7} {:>7}", "factor", "value", "clips", "rms cm",
                  "gross%", "fconf%"));
  for (const GroupScore& g : s.groups) {
    add(fmt::format("{:<10} {:<13} {:>5} {:>8.1f} {:>7.1f} {:>7.1f}", g.factor, g.value, g.clips,
                    g.rms_mean_m * 100, g.gross_share * 100, g.false_confident_share * 100));
  }
  add("");
  add(summary_line(split, s));
  return out;
}

std::string benchmark_csv(const std::vector<ClipScore>& clips) {
  std::string out =
      "clip,distance_m,distance_bin,skin_type,person,room,occlusion,bystander,frames,"
      "estimated_frames,rms_m,median_m,p90_m,gross_frames,false_confident_frames,"
      "tracking_frames,frames_to_lock,out_of_view_frames\n";
  for (const ClipScore& c : clips) {
    out += fmt::format("{},{:.3f},{},{},{},{},{},{},{},{},{:.5f},{:.5f},{:.5f},{},{},{},{},{}\n",
                       c.name, c.factors.distance_m, distance_group(c.factors.distance_m),
                       c.factors.skin_type, c.factors.person, c.factors.room, c.factors.occlusion,
                       c.factors.bystander, c.frames, c.estimated_frames, c.rms_m, c.median_m,
                       c.p90_m, c.gross_frames, c.false_confident_frames, c.tracking_frames,
                       c.frames_to_lock, c.out_of_view_frames);
  }
  return out;
}

}  // namespace hmc::pipeline
