#include "cues/skin/skin_cue.h"

#include <algorithm>
#include <opencv2/imgproc.hpp>

#include "cues/preprocess/sample.h"

namespace hmc::cues {

SkinPrepare::SkinPrepare(const SkinModel& model, const SkinConfig& config,
                         const SkinAdaptationConfig& adapt)
    : config_(config), skin_(model, adapt), motion_(config.motion), detector_(config.blobs) {}

void SkinPrepare::process(const PreprocessedFrame& in, SkinMeasurement& out) {
  check_preprocessed(in, "sd (2D skin colour)");
  out.valid = false;
  skin_.back_project(in.left, out.probability);
  if (config_.use_motion_mask) {
    motion_.process(in.grey_left, in.t_left_ns, out.motion);
    cv::bitwise_and(out.probability, out.motion, out.probability);
  } else {
    out.motion.create(in.left.size(), CV_8UC1);
    out.motion.setTo(255);
  }
  detector_.process(out.probability, in.left, out.mask, out.blobs);
  const float trunc = static_cast<float>(config_.truncate_px);
  out.truncate_px = trunc;
  out.hidden_part_px = static_cast<float>(config_.hidden_part_px);
  out.occluded_hand_px = static_cast<float>(config_.occluded_hand_px);
  if (out.blobs.count == 0) {
    out.distance.create(in.left.size(), CV_32F);
    out.distance.setTo(trunc);
    out.valid = true;
    return;
  }
  // Region distance from the pixels of kept blobs (small dropped blobs are not in the mask
  // as blobs, but they are few pixels; keeping the raw mask is cheaper than relabelling).
  cv::bitwise_not(out.mask, inverted_);
  cv::distanceTransform(inverted_, out.distance, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
  if (config_.centroid_weight > 0.0) {
    markers_.create(in.left.size(), CV_8UC1);
    markers_.setTo(255);
    const auto pixel = [&](const Eigen::Vector2f& p) {
      return cv::Point(std::clamp(static_cast<int>(p.x() + 0.5f), 0, markers_.cols - 1),
                       std::clamp(static_cast<int>(p.y() + 0.5f), 0, markers_.rows - 1));
    };
    for (int i = 0; i < out.blobs.count; ++i) {
      const SkinBlob& blob = out.blobs.blobs[i];
      const float reach = config_.centroid_along_axis
                              ? std::max(0.0f, blob.half_length_px - blob.half_width_px)
                              : 0.0f;
      const cv::Point a = pixel(blob.centroid + reach * blob.axis);
      const cv::Point b = pixel(blob.centroid - reach * blob.axis);
      cv::line(markers_, a, b, cv::Scalar(0), 1, cv::LINE_8);
    }
    cv::distanceTransform(markers_, centroid_distance_, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
    cv::scaleAdd(centroid_distance_, config_.centroid_weight, out.distance, out.distance);
  }
  cv::threshold(out.distance, out.distance, trunc, 0.0, cv::THRESH_TRUNC);
  out.valid = true;
}

float skin_score(const model::ModelView& view, const SkinMeasurement& m) {
  const model::CameraView& cam = view.cameras[0];
  const float t = m.truncate_px;
  const auto at = [&](const Eigen::Vector2f& p, bool visible) {
    return visible ? sample_nearest(m.distance, p.x(), p.y(), t) : m.hidden_part_px;
  };
  float sum = at(cam.head, cam.face_visible);
  if (view.mask == model::PartMask::kTorsoHead) return sum;
  sum += cam.hand_l_occluded ? m.occluded_hand_px : at(cam.hand_l, cam.hand_l_visible);
  sum += cam.hand_r_occluded ? m.occluded_hand_px : at(cam.hand_r, cam.hand_r_visible);
  return sum / 3.0f;
}

}  // namespace hmc::cues
