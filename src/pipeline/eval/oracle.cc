#include "pipeline/eval/oracle.h"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "cues/preprocess/sample.h"
#include "drivers/recording/replay_source.h"
#include "model/projector.h"
#include "model/stereo_rig.h"
#include "pf/filters/upright_prior.h"
#include "pipeline/eval/metrics.h"
#include "pipeline/eval/pose_reader.h"
#include "pipeline/tracker/cue_stages.h"
#include "pipeline/tracker/skin_adaptation_loop.h"

namespace hmc::pipeline {

namespace {

/// The points the skin cues look for on `pose`: face skin, left and right palm centre, W, m.
std::array<Eigen::Vector3d, 3> skin_points(const model::Pose& pose) {
  return {pose.face_skin, pose.hand_centre_l, pose.hand_centre_r};
}

/// OracleFrame::blob_gap_m and candidate_gap_m for the parts of `pose`. `!(d >= best)` is a
/// NaN-aware minimum: the first distance replaces the NaN of "none yet".
void blob_gaps(const model::Pose& pose, const cues::Blobs3DMeasurement& m, OracleFrame& f) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::array<Eigen::Vector3d, 3> parts = skin_points(pose);
  for (int p = 0; p < 3; ++p) {
    double any = nan;
    for (int k = 0; k < m.point_count; ++k) {
      const double d = (m.points[k].p_W - parts[p]).norm();
      if (!(d >= any)) any = d;
    }
    double scored = nan;
    if (p == 0) {
      for (int i = 0; i < m.head_scored_candidates; ++i) {
        const double d = (m.head_candidates_W[i] - parts[p]).norm();
        if (!(d >= scored)) {
          scored = d;
          f.head_blob_offset_W = m.head_candidates_W[i] - parts[p];
        }
      }
    } else {
      for (int i = 0; i < m.hand_candidate_count; ++i) {
        const cues::Blob3D& blob = m.points[m.hand_candidates[i]];
        for (int e = 0; e < blob.hand_point_count(); ++e) {
          const double d = (blob.hand_point(e) - parts[p]).norm();
          if (!(d >= scored)) scored = d;
        }
      }
    }
    f.blob_gap_m[p] = any;
    f.candidate_gap_m[p] = scored;
  }
}

/// I_SD at the projected head and palm centres of `pose`, px.
std::array<double, 3> skin_distances(const model::Pose& pose, const model::StereoRig& rig,
                                     const cues::PreprocessedFrame& pre,
                                     const cues::SkinMeasurement& sd) {
  std::array<double, 3> out{};
  if (!sd.valid) return out;
  const Eigen::Isometry3d T_C_W = pre.T_W_C.inverse();
  const std::array<Eigen::Vector3d, 3> parts = skin_points(pose);
  for (int p = 0; p < 3; ++p) {
    const Eigen::Vector3d p_C = T_C_W * parts[p];
    const Eigen::Vector2d uv = rig.project_left(p_C);
    out[p] = p_C.z() > 0 ? cues::sample_nearest(sd.distance, static_cast<float>(uv.x()),
                                                static_cast<float>(uv.y()), sd.truncate_px)
                         : sd.truncate_px;
  }
  return out;
}

double median(std::vector<double> v) {
  std::erase_if(v, [](double x) { return !std::isfinite(x); });
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

/// OracleReport::dump for frame `frame_seq`: its 3d-cue masks, the left image marked with the
/// truth joints, the truth fit `pose`, the blobs and the estimate, and the blob list.
OracleDump dump_frame(uint64_t frame_seq, const CueFrame& frame, const model::StereoRig& rig,
                      const model::BodyModel& body, const model::JointSet& truth,
                      const model::Pose& pose, const TrackedPoses& estimates) {
  const cues::Blobs3DMeasurement& b = frame.blobs3d;
  OracleDump dump;
  dump.seq = frame_seq;
  // Clones: the stages reuse their buffers on the next frame.
  if (!b.mask[0].empty()) dump.images.emplace_back("skin_l", b.mask[0].clone());
  if (!b.mask[1].empty()) dump.images.emplace_back("skin_r", b.mask[1].clone());
  if (!b.motion.empty()) dump.images.emplace_back("motion", b.motion.clone());
  // The person regions, brighter by rank (the best brightest).
  const cues::PersonMeasurement& people = frame.person;
  if (!people.labels.empty()) {
    cv::Mat shown(people.labels.size(), CV_8U, cv::Scalar(0));
    for (std::size_t k = 0; k < people.candidates.size(); ++k) {
      shown.setTo(cv::Scalar(255 - 30 * static_cast<int>(k)),
                  people.labels == people.candidates[k].label);
    }
    dump.images.emplace_back("person", shown);
    // The metric depth the regions were found in: nearer brighter, 8 m and no match black.
    cv::Mat depth8;
    people.depth.convertTo(depth8, CV_8U, -255.0 / 8.0, 255.0);
    depth8.setTo(cv::Scalar(0), people.depth <= 0.0f);
    dump.images.emplace_back("depth", depth8);
  }
  for (const cues::PersonCandidate& c : people.candidates) {
    dump.lines.push_back(fmt::format(
        "  person region {}: box {}x{} at ({}, {}), {:.2f} m away, top {:.2f} m high, width "
        "{:.2f} m, depth extent {:.2f} m, score {:.2f}{}",
        c.label, c.box.width, c.box.height, c.box.x, c.box.y, c.distance_m, c.height_m, c.width_m,
        c.depth_extent_m, c.score, c.face ? " (face)" : ""));
  }
  // The truth fit's head and palm centres (green) and joints (yellow) on the left image.
  cv::Mat marked = frame.pre.left.clone();
  const Eigen::Isometry3d T_C_W = frame.pre.T_W_C.inverse();
  const auto mark = [&](const Eigen::Vector3d& p_W, const cv::Scalar& colour) {
    const Eigen::Vector2d uv = rig.project_left(T_C_W * p_W);
    cv::circle(marked, cv::Point(cvRound(uv.x()), cvRound(uv.y())), 3, colour, 1);
  };
  for (const Eigen::Vector3d& j : truth) mark(j, cv::Scalar(0, 255, 255));
  mark(pose.joints[model::kHeadJoint], cv::Scalar(0, 255, 0));
  mark(pose.hand_centre_l, cv::Scalar(0, 255, 0));
  mark(pose.hand_centre_r, cv::Scalar(0, 255, 0));
  for (int k = 0; k < b.point_count; ++k) mark(b.points[k].p_W, cv::Scalar(255, 0, 255));
  // The tracker's estimate, if any, in red.
  if (const auto e = estimates.states.find(frame_seq); e != estimates.states.end()) {
    const model::Pose estimate_pose = body.pose(e->second);
    for (const Eigen::Vector3d& j : estimate_pose.joints) mark(j, cv::Scalar(0, 0, 255));
  }
  dump.images.emplace_back("left", marked);
  dump.lines.push_back(fmt::format("frame {}: {} left blobs, {} right, {} triangulated", frame_seq,
                                   b.blobs[0].count, b.blobs[1].count, b.point_count));
  for (int k = 0; k < b.point_count; ++k) {
    const cues::Blob3D& p = b.points[k];
    dump.lines.push_back(fmt::format(
        "  blob {} W ({:.3f} {:.3f} {:.3f}) area {:.4f} m2 moving {:.2f}{}", k, p.p_W.x(),
        p.p_W.y(), p.p_W.z(), p.metric_area_m2, p.moving_fraction, k == b.head ? " head" : ""));
  }
  const auto xyz = [](const Eigen::Vector3d& v) {
    return fmt::format("({:.3f} {:.3f} {:.3f})", v.x(), v.y(), v.z());
  };
  dump.lines.push_back(fmt::format("  truth fit head {} hand l {} hand r {}",
                                   xyz(pose.joints[model::kHeadJoint]), xyz(pose.hand_centre_l),
                                   xyz(pose.hand_centre_r)));
  return dump;
}

bool has_finite_joint(const model::JointSet& joints) {
  return std::any_of(joints.begin(), joints.end(),
                     [](const Eigen::Vector3d& p) { return p.array().isFinite().any(); });
}

/// "seqs A..B" of the recording's frames.csv, for messages.
std::string seq_range(const drivers::ReplaySource& source) {
  const std::vector<drivers::FrameRow>& rows = source.rows();
  return rows.empty() ? std::string("no frames")
                      : fmt::format("seqs {}..{}", rows.front().seq, rows.back().seq);
}

bool has_frame(const drivers::ReplaySource& source, uint64_t seq) {
  const std::vector<drivers::FrameRow>& rows = source.rows();
  const auto it =
      std::lower_bound(rows.begin(), rows.end(), seq,
                       [](const drivers::FrameRow& f, uint64_t s) { return f.seq < s; });
  return it != rows.end() && it->seq == seq;
}

/// Poses of a seq the recording does not have are another recording's (or a looping replay's
/// later passes): scoring the rest would compare poses with the wrong frames' truth.
void check_estimates_of(const drivers::ReplaySource& source, const TrackedPoses& estimates) {
  for (const auto& [seq, state] : estimates.states) {
    if (has_frame(source, seq)) continue;
    const auto line = estimates.lines.find(seq);
    const std::string where = estimates.file.empty() ? std::string("the poses")
                              : line == estimates.lines.end()
                                  ? estimates.file.string()
                                  : fmt::format("{}:{}", estimates.file.string(), line->second);
    throw std::runtime_error(fmt::format(
        "{}: seq {} is not a frame of {} ({}): these are the poses of another recording (or of "
        "a looping replay); give the poses of an hmc-track run on this recording",
        where, seq, source.dir().string(), seq_range(source)));
  }
}

void check_dump_seq(const drivers::ReplaySource& source, uint64_t seq) {
  if (!has_frame(source, seq)) {
    throw OracleDumpError(fmt::format("frame {} is not in {} ({}); give one of its seqs", seq,
                                      source.dir().string(), seq_range(source)));
  }
  const std::ptrdiff_t row = drivers::find_truth(source.truth(), seq);
  if (row < 0 || !has_finite_joint(source.truth()[static_cast<std::size_t>(row)].joints_W)) {
    throw OracleDumpError(fmt::format(
        "frame {} has no finite truth in {}/truth.csv, so it is not fitted; give a frame with "
        "truth",
        seq, source.dir().string()));
  }
}

}  // namespace

TrackedPoses read_tracked_poses(const std::filesystem::path& file) {
  // The state is all the oracle scores; a record without a status (older files) is searching.
  PoseFields required;
  required.t_device_ns = required.status = required.joints = false;
  TrackedPoses out;
  out.file = file;
  for (const PoseLine& p : read_poses(file, required)) {
    out.states[p.seq] = p.state;
    out.lines.emplace(p.seq, p.line);
    if (p.status == pf::TrackStatus::kTracking) out.tracking.insert(p.seq);
    if (p.status == pf::TrackStatus::kLost) out.lost.insert(p.seq);
  }
  if (out.states.empty()) {
    throw std::runtime_error(file.string() +
                             ": no pose in the file; give the poses.jsonl of an hmc-track run "
                             "on the recording");
  }
  return out;
}

pf::TrackStatus TrackedPoses::status(uint64_t seq) const {
  if (tracking.count(seq) > 0) return pf::TrackStatus::kTracking;
  if (lost.count(seq) > 0) return pf::TrackStatus::kLost;
  return pf::TrackStatus::kSearching;
}

OracleReport run_oracle(const TrackerConfig& config, const std::filesystem::path& config_dir,
                        const std::filesystem::path& recording, const TrackedPoses& estimates,
                        std::optional<uint64_t> dump_seq) {
  drivers::ReplayConfig replay_config = config.replay;
  replay_config.realtime = false;
  drivers::ReplaySource source(recording, replay_config);
  if (!source.has_truth()) throw std::runtime_error(recording.string() + ": no truth.csv");
  require_scorable_truth(source.truth(), source.rows(), recording / "truth.csv");
  check_estimates_of(source, estimates);
  if (dump_seq) check_dump_seq(source, *dump_seq);
  const model::BodyModel body(config.body);
  const model::StereoRig rig(source.calibration(),
                             cv::Size(config.run.processing_width, config.run.processing_height));
  const model::Projector projector(body, rig, config.projector);
  CueStages stages(config, body, rig, projector, config_dir);
  if (dump_seq && stages.blobs3d() == nullptr) {
    throw OracleDumpError(
        "the dump is of the 3d cue's masks, and the config's cues.cues has no "
        "3d; add it");
  }
  CueFrame frame;
  stages.allocate(frame);
  model::TruthFitter fitter(body);
  JointRmsAccumulator floor;
  JointRmsAccumulator estimate_rms;
  OracleReport report;
  report.recording = recording.string();
  const bool adapts = config.cues.skin_adapt.enabled && stages.skin_model() != nullptr;
  report.skin_adaptation_replayed = adapts && !estimates.tracking.empty();
  report.skin_adaptation_not_replayed = adapts && !report.skin_adaptation_replayed;
  std::unique_ptr<SkinAdaptationLoop> skin_adaptation;
  if (report.skin_adaptation_replayed) {
    skin_adaptation = std::make_unique<SkinAdaptationLoop>(
        *stages.skin_model(), rig, config.cues.skin_adapt, config.run.max_in_flight);
  }
  uint64_t ordinal = 0;
  std::array<double, cues::kCueCount> fit_sum{};
  std::array<double, cues::kCueCount> est_sum{};
  std::array<int, cues::kCueCount> cue_frames{};

  // The filter's lean prior (pf/filters/likelihood.cc), which it adds to the cues' log l.
  const pf::UprightPrior prior = config.filter.upright_prior();
  const auto upright_prior = [&prior](const model::State& x) {
    return prior.log_prior(x[model::kTorsoPitch], x[model::kTorsoRoll]);
  };
  // The cues' log l under the torso+head mask, which the partitioned filters' first layer weighs.
  const auto torso_head_log_l = [&stages](const model::State& x) {
    cues::CueTerms terms;
    stages.likelihood().evaluate(x, model::PartMask::kTorsoHead, &terms);
    return terms.log_likelihood;
  };
  StereoFrame raw;
  model::Pose pose;
  for (; source.next(raw); ++ordinal) {
    bool skin_adapted = false;
    if (skin_adaptation) {
      const cues::SkinChroma chroma = skin_adaptation->for_frame(ordinal);
      if (stages.skin() != nullptr) stages.skin()->set_skin_chroma(chroma);
      if (stages.blobs3d() != nullptr) stages.blobs3d()->set_skin_chroma(chroma);
      skin_adapted = chroma.valid;
    }
    const std::ptrdiff_t row = drivers::find_truth(source.truth(), raw.seq);
    if (row < 0) continue;
    const model::JointSet& truth = source.truth()[static_cast<std::size_t>(row)].joints_W;
    if (!has_finite_joint(truth)) continue;  // every joint out of view: nothing to fit
    stages.process_serial(raw, frame);
    if (skin_adaptation) {
      const auto e = estimates.states.find(raw.seq);
      skin_adaptation->update(ordinal, estimates.status(raw.seq), body,
                              e != estimates.states.end() ? e->second : model::State::Zero(), pose,
                              frame.pre, frame.blobs3d);
    }
    OracleFrame f;
    f.seq = raw.seq;
    f.skin_adapted = skin_adapted;
    f.truth_fit = fitter.fit(truth);
    body.pose(f.truth_fit.state, pose);
    floor.add(pose.joints, truth);
    const auto mean_error = [&](const model::JointSet& joints) {
      double sum = 0.0;
      int n = 0;
      for (int j = 0; j < model::kJointCount; ++j) {
        if (!truth[j].allFinite()) continue;
        sum += (joints[j] - truth[j]).norm();
        ++n;
      }
      return n > 0 ? sum / n : 0.0;
    };
    f.fit_error_m = mean_error(pose.joints);
    const Eigen::Isometry3d T_C_W_frame = frame.pre.T_W_C.inverse();
    const auto chest_depth = [&](const model::Pose& p) {
      return (T_C_W_frame * (0.5 * (p.joints[model::kShoulderL] + p.joints[model::kShoulderR])))
          .z();
    };
    f.fit_chest_depth_m = chest_depth(pose);
    if (!frame.person.candidates.empty()) {
      f.person_distance_m = frame.person.candidates.front().distance_m;
    }
    if (stages.skin() != nullptr) {
      f.skin_distance_fit_px = skin_distances(pose, rig, frame.pre, frame.sd);
    }
    if (stages.blobs3d() != nullptr) {
      blob_gaps(pose, frame.blobs3d, f);
      if (dump_seq && raw.seq == *dump_seq) {
        report.dump = dump_frame(raw.seq, frame, rig, body, truth, pose, estimates);
      }
    }
    stages.likelihood().evaluate(f.truth_fit.state, model::PartMask::kFullBody, &f.fit_terms);
    f.fit_torso_log_l = torso_head_log_l(f.truth_fit.state);
    f.fit_prior = upright_prior(f.truth_fit.state);
    ++report.frames;
    const auto e = estimates.states.find(raw.seq);
    if (e != estimates.states.end()) {
      f.has_estimate = true;
      f.estimate = e->second;
      body.pose(f.estimate, pose);
      estimate_rms.add(pose.joints, truth);
      f.estimate_error_m = mean_error(pose.joints);
      f.estimate_chest_depth_m = chest_depth(pose);
      if (stages.skin() != nullptr) {
        f.skin_distance_estimate_px = skin_distances(pose, rig, frame.pre, frame.sd);
        for (int p = 0; p < 3; ++p) {
          report.mean_skin_distance_fit_px[p] += f.skin_distance_fit_px[p];
          report.mean_skin_distance_estimate_px[p] += f.skin_distance_estimate_px[p];
        }
      }
      stages.likelihood().evaluate(f.estimate, model::PartMask::kFullBody, &f.estimate_terms);
      f.estimate_torso_log_l = torso_head_log_l(f.estimate);
      f.estimate_prior = upright_prior(f.estimate);
      ++report.frames_with_estimate;
      const bool higher = f.fit_terms.log_likelihood + f.fit_prior >
                          f.estimate_terms.log_likelihood + f.estimate_prior;
      (higher ? report.truth_fit_higher : report.truth_fit_lower) += 1;
      if (f.estimate_error_m > f.fit_error_m + report.bad_margin_m) {
        ++report.bad_frames;
        if (higher) ++report.bad_truth_fit_higher;
        for (int c = 0; c < cues::kCueCount; ++c) {
          if (!f.fit_terms.present[c] || !f.estimate_terms.present[c]) continue;
          fit_sum[c] += f.fit_terms.distance[c];
          est_sum[c] += f.estimate_terms.distance[c];
          ++cue_frames[c];
        }
      }
    }
    report.per_frame.push_back(f);
  }
  for (int c = 0; c < cues::kCueCount; ++c) {
    if (cue_frames[c] == 0) continue;
    report.fit_distance_bad[c] = fit_sum[c] / cue_frames[c];
    report.estimate_distance_bad[c] = est_sum[c] / cue_frames[c];
  }
  for (int p = 0; p < 3; ++p) {
    std::vector<double> any, scored;
    for (const OracleFrame& f : report.per_frame) {
      any.push_back(f.blob_gap_m[p]);
      scored.push_back(f.candidate_gap_m[p]);
    }
    report.median_blob_gap_m[p] = median(any);
    report.median_candidate_gap_m[p] = median(scored);
  }
  for (int p = 0; p < 3 && report.frames_with_estimate > 0; ++p) {
    report.mean_skin_distance_fit_px[p] /= report.frames_with_estimate;
    report.mean_skin_distance_estimate_px[p] /= report.frames_with_estimate;
  }
  report.floor = floor.report();
  report.estimate = estimate_rms.report();
  report.poses = static_cast<int>(estimates.states.size());
  if (report.frames == 0) {
    throw std::runtime_error(fmt::format(
        "{}: no replayed frame has finite truth ({} frames replayed); check replay.start_frame "
        "and replay.max_frames, and the damaged frames logged above",
        recording.string(), ordinal));
  }
  if (report.poses > 0 && report.frames_with_estimate == 0) {
    throw std::runtime_error(fmt::format(
        "{}: none of its {} poses is of one of the {} frames scored (with finite truth) of {}; "
        "give the poses of an hmc-track run on this recording",
        estimates.file.empty() ? std::string("the poses") : estimates.file.string(), report.poses,
        report.frames, recording.string()));
  }
  if (dump_seq && !report.dump) {
    throw OracleDumpError(fmt::format(
        "frame {} was not replayed (replay.start_frame, replay.max_frames, or skipped as "
        "damaged), so nothing was dumped",
        *dump_seq));
  }
  return report;
}

std::string format_oracle_report(const OracleReport& r) {
  std::string s = fmt::format("oracle: {} ({} frames, {} with an estimate", r.recording, r.frames,
                              r.frames_with_estimate);
  s += r.poses > 0 ? fmt::format(": {} of the {} poses given)\n", r.frames_with_estimate, r.poses)
                   : std::string(")\n");
  if (r.skin_adaptation_replayed) {
    s += "  skin and 3D-blob terms use the tracker's per-person skin model, replayed from the "
         "estimate's head on its tracking frames\n";
  }
  if (r.skin_adaptation_not_replayed) {
    s += "  note: skin and 3D-blob terms use the generic skin model; the tracker's per-person "
         "adaptation (cues.skin_adapt) is not replayed (--set cues.skin_adapt.enabled=false to "
         "compare like with like)\n";
  }
  s += fmt::format("  {:<12} {:>10} {:>12}\n", "joint", "floor cm", "estimate cm");
  for (int j = 0; j < model::kJointCount; ++j) {
    s += fmt::format("  {:<12} {:>10.1f} {:>12.1f}\n", model::kJointNames[j],
                     100.0 * r.floor.joints[j].rms_m, 100.0 * r.estimate.joints[j].rms_m);
  }
  s += fmt::format("  {:<12} {:>10.1f} {:>12.1f}\n", "mean", 100.0 * r.floor.mean_rms_m,
                   100.0 * r.estimate.mean_rms_m);
  s += fmt::format(
      "  truth fit to the nearest 3D skin blob, median cm (any blob / scored candidates): head "
      "{:.1f} / {:.1f}, hand l {:.1f} / {:.1f}, hand r {:.1f} / {:.1f}\n",
      100.0 * r.median_blob_gap_m[0], 100.0 * r.median_candidate_gap_m[0],
      100.0 * r.median_blob_gap_m[1], 100.0 * r.median_candidate_gap_m[1],
      100.0 * r.median_blob_gap_m[2], 100.0 * r.median_candidate_gap_m[2]);
  if (r.frames_with_estimate > 0) {
    const double n = r.frames_with_estimate;
    s += fmt::format(
        "  log l(truth fit) > log l(estimate) in {:.0f} % of frames (search), <= in {:.0f} % "
        "(likelihood)\n",
        100.0 * r.truth_fit_higher / n, 100.0 * r.truth_fit_lower / n);
    s += fmt::format(
        "  skin distance I_SD, mean px (truth fit / estimate): head {:.1f} / {:.1f}, hand l "
        "{:.1f} / {:.1f}, hand r {:.1f} / {:.1f}\n",
        r.mean_skin_distance_fit_px[0], r.mean_skin_distance_estimate_px[0],
        r.mean_skin_distance_fit_px[1], r.mean_skin_distance_estimate_px[1],
        r.mean_skin_distance_fit_px[2], r.mean_skin_distance_estimate_px[2]);
    s += fmt::format(
        "  frames with the estimate > {:.0f} cm worse than the fit: {}; truth fit higher in {} "
        "of them\n",
        100.0 * r.bad_margin_m, r.bad_frames, r.bad_truth_fit_higher);
    if (r.bad_frames > 0) {
      s += "  mean cue distance on those frames (truth fit / estimate):";
      for (int c = 0; c < cues::kCueCount; ++c) {
        if (r.fit_distance_bad[c] == 0.0 && r.estimate_distance_bad[c] == 0.0) continue;
        s += fmt::format(" {} {:.3f} / {:.3f}", cues::kCueNames[c], r.fit_distance_bad[c],
                         r.estimate_distance_bad[c]);
      }
      s += "\n";
    }
  }
  return s;
}

}  // namespace hmc::pipeline
