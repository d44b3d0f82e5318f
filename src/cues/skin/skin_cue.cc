#include "cues/skin/skin_cue.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <utility>

#include "cues/preprocess/sample.h"

namespace hmc::cues {

SkinPrepare::SkinPrepare(const SkinModel& model, const SkinConfig& config,
                         const SkinAdaptationConfig& adapt)
    : config_(config), skin_(model, adapt), detector_(config.blobs) {}

void SkinPrepare::process(const PreprocessedFrame& in, SkinMeasurement& out) {
  find_skin(in, out);
  measure(out);
}

void SkinPrepare::find_skin(const PreprocessedFrame& in, SkinMeasurement& out) {
  check_preprocessed(in, "sd (2D skin colour)");
  out.valid = false;
  skin_.back_project(in.left, out.probability);
  detector_.process(out.probability, in.left, out.mask, out.blobs);
}

void SkinPrepare::measure(SkinMeasurement& out) {
  if (out.mask.empty()) throw std::logic_error("SkinPrepare::measure before find_skin");
  const cv::Size size = out.mask.size();
  const float trunc = static_cast<float>(config_.truncate_px);
  out.truncate_px = trunc;
  out.hidden_part_px = static_cast<float>(config_.hidden_part_px);
  out.occluded_hand_px = static_cast<float>(config_.occluded_hand_px);
  if (out.blobs.count == 0) {
    out.distance.create(size, CV_32F);
    out.distance.setTo(trunc);
    out.valid = true;
    return;
  }
  // Region distance from the pixels of kept blobs (small dropped blobs are not in the mask
  // as blobs, but they are few pixels; keeping the raw mask is cheaper than relabelling).
  const auto pixel = [&](const Eigen::Vector2f& p) {
    return cv::Point(std::clamp(static_cast<int>(p.x() + 0.5f), 0, out.mask.cols - 1),
                     std::clamp(static_cast<int>(p.y() + 0.5f), 0, out.mask.rows - 1));
  };
  std::array<std::pair<cv::Point, cv::Point>, SkinBlobs::kMaxBlobs> lines;
  cv::Rect box = cv::boundingRect(out.mask);
  const auto include = [&box](cv::Point p) { box |= cv::Rect(p, cv::Size(1, 1)); };
  for (int i = 0; i < out.blobs.count && config_.centroid_weight > 0.0; ++i) {
    const SkinBlob& blob = out.blobs.blobs[i];
    const float reach = config_.centroid_along_axis
                            ? std::max(0.0f, blob.half_length_px - blob.half_width_px)
                            : 0.0f;
    lines[i] = {pixel(blob.centroid + reach * blob.axis), pixel(blob.centroid - reach * blob.axis)};
    include(lines[i].first);
    include(lines[i].second);
  }
  // Every distance is truncated at truncate_px, and every zero of both transforms lies in `box`:
  // farther than that from it each pixel truncates, and within it the transforms of the box
  // equal those of the whole image (the nearest zero is in the box). So only the box is
  // transformed, the same values at a fraction of the cost.
  const int margin = static_cast<int>(std::ceil(trunc)) + 1;
  box = cv::Rect(box.x - margin, box.y - margin, box.width + 2 * margin, box.height + 2 * margin) &
        cv::Rect(0, 0, out.mask.cols, out.mask.rows);
  out.distance.create(size, CV_32F);
  out.distance.setTo(trunc);
  // Full-size scratch images viewed through the box, so that no box size reallocates them.
  inverted_.create(size, CV_8UC1);
  cv::Mat distance = out.distance(box), inverted = inverted_(box);
  cv::bitwise_not(out.mask(box), inverted);
  cv::distanceTransform(inverted, distance, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
  if (config_.centroid_weight > 0.0) {
    markers_.create(size, CV_8UC1);
    centroid_distance_.create(size, CV_32F);
    cv::Mat markers = markers_(box), centroid_distance = centroid_distance_(box);
    markers.setTo(255);
    for (int i = 0; i < out.blobs.count; ++i) {
      cv::line(markers, lines[i].first - box.tl(), lines[i].second - box.tl(), cv::Scalar(0), 1,
               cv::LINE_8);
    }
    cv::distanceTransform(markers, centroid_distance, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
    cv::scaleAdd(centroid_distance, config_.centroid_weight, distance, distance);
  }
  cv::threshold(distance, distance, trunc, 0.0, cv::THRESH_TRUNC);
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
