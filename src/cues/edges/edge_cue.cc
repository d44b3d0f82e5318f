#include "cues/edges/edge_cue.h"

#include <algorithm>
#include <opencv2/imgproc.hpp>

namespace hmc::cues {

EdgePrepare::EdgePrepare(const EdgeConfig& config) : config_(config), motion_(config.motion) {
  config_.validate();
}

void EdgePrepare::process(const PreprocessedFrame& in, EdgeMeasurement& out) {
  check_preprocessed(in, "ed (moving edges)");
  out.valid = false;
  cv::GaussianBlur(in.grey_left, blurred_, cv::Size(3, 3), 0.0);
  cv::Canny(blurred_, raw_edges_, config_.canny_low, config_.canny_high, 3, true);
  if (config_.use_motion_mask) {
    motion_.process(in.grey_left, in.t_left_ns, out.motion);
    out.edges.create(raw_edges_.size(), CV_8UC1);
    out.edges.setTo(0);
    raw_edges_.copyTo(out.edges, out.motion);
  } else {
    out.motion.create(raw_edges_.size(), CV_8UC1);
    out.motion.setTo(255);
    raw_edges_.copyTo(out.edges);
  }
  cv::bitwise_not(out.edges, inverted_);
  cv::distanceTransform(inverted_, out.distance, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
  cv::threshold(out.distance, out.distance, config_.truncate_px, 0.0, cv::THRESH_TRUNC);
  out.truncate_px = static_cast<float>(config_.truncate_px);
  out.valid = true;
}

float edge_score(const model::ModelView& view, const EdgeMeasurement& m) {
  const model::CameraView& cam = view.cameras[0];
  const int n = std::min(cam.contour_count, model::CameraView::kMaxContourPoints);
  if (n <= 0) return m.truncate_px;
  float sum = 0.0f;
  for (int i = 0; i < n; ++i) {
    sum += sample_nearest(m.distance, cam.contour[i].x(), cam.contour[i].y(), m.truncate_px);
  }
  return sum / static_cast<float>(n);
}

}  // namespace hmc::cues
