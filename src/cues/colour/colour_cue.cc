#include "cues/colour/colour_cue.h"

#include <algorithm>
#include <cmath>

namespace hmc::cues {

ColourPrepare::ColourPrepare(const ColourConfig& config) : config_(config) {}

void ColourPrepare::process(const PreprocessedFrame& in, ColourMeasurement& out) {
  check_preprocessed(in, "c (colour histograms)");
  out.valid = false;
  out.bins.create(in.left.size(), CV_8UC1);
  const int min_sum = std::max(1, config_.min_sum);
  for (int y = 0; y < in.left.rows; ++y) {
    const cv::Vec3b* p = in.left.ptr<cv::Vec3b>(y);
    uint8_t* o = out.bins.ptr<uint8_t>(y);
    for (int x = 0; x < in.left.cols; ++x) {
      const int b = p[x][0], g = p[x][1], r = p[x][2];
      const int sum = b + g + r;
      if (sum < min_sum) {
        o[x] = kColourBins - 1;
        continue;
      }
      const int rb = std::min(kChromaBins - 1, r * kChromaBins / sum);
      const int gb = std::min(kChromaBins - 1, g * kChromaBins / sum);
      o[x] = static_cast<uint8_t>(rb * kChromaBins + gb);
    }
  }
  out.reference = reference_;
  out.has_reference = has_reference_;
  out.config = config_;
  out.valid = true;
}

int ColourPrepare::learn_reference(const model::ModelView& view, const ColourMeasurement& m) {
  int learnt = 0;
  for (int i = 0; i < kColourRoiCount; ++i) {
    has_reference_[i] = colour_roi_histogram(view, m, i, reference_[i]);
    learnt += has_reference_[i] ? 1 : 0;
  }
  return learnt;
}

void ColourPrepare::clear_reference() { has_reference_.fill(false); }

bool ColourPrepare::has_reference() const {
  return std::any_of(has_reference_.begin(), has_reference_.end(), [](bool b) { return b; });
}

bool colour_roi_histogram(const model::ModelView& view, const ColourMeasurement& m, int roi,
                          ColourHistogram& out) {
  const int segment = kColourRoiSegments[roi];
  if (!model::segment_in_mask(segment, view.mask) || m.bins.empty()) return false;
  const model::SegmentView& sv = view.cameras[0].segments[segment];
  if (!sv.in_front) return false;
  const ColourConfig& c = m.config;
  const Eigen::Vector2f axis = sv.b - sv.a;
  const float length = axis.norm();
  const Eigen::Vector2f dir =
      length > 1e-6f ? Eigen::Vector2f(axis / length) : Eigen::Vector2f(0.0f, 1.0f);
  const Eigen::Vector2f normal(-dir.y(), dir.x());
  const float half_w = sv.half_width_px * static_cast<float>(c.width_fraction);
  const float lf = static_cast<float>(c.length_fraction);
  out.fill(0.0f);
  int inside = 0;
  const int total = c.samples_along * c.samples_across;
  for (int i = 0; i < c.samples_along; ++i) {
    const float t = 0.5f + lf * ((i + 0.5f) / c.samples_along - 0.5f);
    const Eigen::Vector2f centre = sv.a + t * axis;
    for (int j = 0; j < c.samples_across; ++j) {
      const float s = c.samples_across == 1 ? 0.0f : -1.0f + 2.0f * j / (c.samples_across - 1);
      const Eigen::Vector2f p = centre + (s * half_w) * normal;
      const int x = static_cast<int>(std::floor(p.x() + 0.5f));
      const int y = static_cast<int>(std::floor(p.y() + 0.5f));
      if (x < 0 || y < 0 || x >= m.bins.cols || y >= m.bins.rows) continue;
      out[m.bins.ptr<uint8_t>(y)[x]] += 1.0f;
      ++inside;
    }
  }
  if (inside == 0 || inside < c.min_inside_fraction * total) return false;
  const float scale = 1.0f / static_cast<float>(inside);
  for (float& v : out) v *= scale;
  return true;
}

float bhattacharyya_distance(const ColourHistogram& p, const ColourHistogram& q) {
  float bc = 0.0f;
  for (int i = 0; i < kColourBins; ++i) bc += std::sqrt(p[i] * q[i]);
  return std::sqrt(std::max(0.0f, 1.0f - bc));
}

std::optional<float> colour_score(const model::ModelView& view, const ColourMeasurement& m) {
  if (!m.available()) return std::nullopt;
  float sum = 0.0f;
  int rois = 0;
  int expected = 0;
  ColourHistogram h;
  for (int i = 0; i < kColourRoiCount; ++i) {
    if (!m.has_reference[i] || !model::segment_in_mask(kColourRoiSegments[i], view.mask)) {
      continue;
    }
    ++expected;
    // A ROI the hypothesis puts outside the image scores as the worst distance, otherwise
    // moving the model off-screen would be an easy way to a good score.
    sum += colour_roi_histogram(view, m, i, h) ? bhattacharyya_distance(h, m.reference[i]) : 1.0f;
    ++rois;
  }
  if (expected == 0) return std::nullopt;
  return sum / static_cast<float>(rois);
}

}  // namespace hmc::cues
