#include "cues/skin/skin_adaptation.h"

#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace hmc::cues {

SkinChromaLearner::SkinChromaLearner(const SkinModel& generic, const SkinAdaptationConfig& config)
    : generic_(generic), config_(config) {
  config_.validate();
}

bool SkinChromaLearner::learn(const cv::Mat& bgr, const Eigen::Vector2f& centre_px, float radius_px,
                              const FaceDepth& depth) {
  if (bgr.empty() || bgr.type() != CV_8UC3) {
    throw std::invalid_argument("SkinChromaLearner::learn: expected a non-empty BGR8 image");
  }
  const bool gated = config_.depth_gate && depth.disparity != nullptr &&
                     !depth.disparity->empty() && depth.disparity_px > 0.0;
  if (gated && (depth.disparity->type() != CV_16SC1 || depth.disparity->size() != bgr.size())) {
    throw std::invalid_argument(
        "SkinChromaLearner::learn: the disparity map must be CV_16S and the image's size");
  }
  // In the map's 1/16 px.
  const double tolerance =
      16.0 * std::max(config_.depth_tolerance * depth.disparity_px, config_.depth_tolerance_px);
  const double lowest = 16.0 * depth.disparity_px - tolerance;
  const double highest = 16.0 * depth.disparity_px + tolerance;
  if (!(radius_px > 0.0f) || !std::isfinite(centre_px.x()) || !std::isfinite(centre_px.y())) {
    return false;
  }
  const int x0 = std::max(0, static_cast<int>(std::floor(centre_px.x() - radius_px)));
  const int x1 = std::min(bgr.cols - 1, static_cast<int>(std::ceil(centre_px.x() + radius_px)));
  const int y0 = std::max(0, static_cast<int>(std::floor(centre_px.y() - radius_px)));
  const int y1 = std::min(bgr.rows - 1, static_cast<int>(std::ceil(centre_px.y() + radius_px)));
  const float r2 = radius_px * radius_px;
  const float threshold = static_cast<float>(config_.pixel_threshold);
  double n = 0.0, sr = 0.0, sg = 0.0, srr = 0.0, srg = 0.0, sgg = 0.0;
  for (int y = y0; y <= y1; ++y) {
    const cv::Vec3b* row = bgr.ptr<cv::Vec3b>(y);
    const int16_t* disparity_row = gated ? depth.disparity->ptr<int16_t>(y) : nullptr;
    const float dy = static_cast<float>(y) - centre_px.y();
    for (int x = x0; x <= x1; ++x) {
      const float dx = static_cast<float>(x) - centre_px.x();
      if (dx * dx + dy * dy > r2) continue;
      if (gated) {
        const int16_t d = disparity_row[x];
        if (d <= 0 || d < lowest || d > highest) continue;
      }
      const int b = row[x][0], g = row[x][1], r = row[x][2];
      // Only what the generic model calls skin: hair, eyes and background at the rim are out.
      if (generic_.probability(b, g, r) < threshold) continue;
      const double s = static_cast<double>(b + g + r);
      const double cr = r / s, cg = g / s;
      n += 1.0;
      sr += cr;
      sg += cg;
      srr += cr * cr;
      srg += cr * cg;
      sgg += cg * cg;
    }
  }
  if (n < config_.min_pixels) return false;
  const Eigen::Vector2d m(sr / n, sg / n);
  Eigen::Matrix2d c;
  c(0, 0) = srr / n - m.x() * m.x();
  c(0, 1) = c(1, 0) = srg / n - m.x() * m.y();
  c(1, 1) = sgg / n - m.y() * m.y();
  if (frames_ == 0) {
    mean_ = m;
    cov_ = c;
  } else {
    // Exponential forgetting of mean and spread; the shift of the mean counts as spread so a
    // drifting estimate widens the model rather than jumping it.
    const double a = config_.learn_rate;
    const Eigen::Vector2d d = m - mean_;
    mean_ += a * d;
    cov_ = (1.0 - a) * (cov_ + a * d * d.transpose()) + a * c;
  }
  ++frames_;
  ++version_;
  return true;
}

void SkinChromaLearner::reset() {
  if (frames_ == 0) return;
  frames_ = 0;
  ++version_;
}

SkinChroma SkinChromaLearner::chroma() const {
  SkinChroma out;
  out.version = version_;
  if (frames_ < config_.warmup_frames) return out;
  out.valid = true;
  out.mean = mean_;
  // Bound each axis' spread and the correlation so the Gaussian stays well conditioned.
  const double s0 =
      std::clamp(std::sqrt(std::max(cov_(0, 0), 0.0)), config_.min_sd, config_.max_sd);
  const double s1 =
      std::clamp(std::sqrt(std::max(cov_(1, 1), 0.0)), config_.min_sd, config_.max_sd);
  const double denom = std::sqrt(std::max(cov_(0, 0) * cov_(1, 1), 1e-30));
  const double rho = std::clamp(cov_(0, 1) / denom, -0.9, 0.9);
  out.cov << s0 * s0, rho * s0 * s1, rho * s0 * s1, s1 * s1;
  return out;
}

AdaptiveSkinModel::AdaptiveSkinModel(const SkinModel& generic, const SkinAdaptationConfig& config)
    : generic_(generic),
      config_(config::validated(config)),
      table_(config_.bins, generic_.file().min_sum) {
  if (config_.bins % generic_.file().bins != 0) {
    throw config::ConfigError("skin_adapt.bins (" + std::to_string(config_.bins) +
                              ") must be a multiple of the skin model's bins (" +
                              std::to_string(generic_.file().bins) + ")");
  }
}

void AdaptiveSkinModel::set_chroma(const SkinChroma& chroma) {
  if (!config_.enabled || !chroma.valid) {
    adapted_ = false;
    return;
  }
  if (adapted_ && chroma.version == version_) return;
  adapted_ = true;
  version_ = chroma.version;
  const int bins = config_.bins;
  const int coarse = generic_.file().bins;
  const int factor = bins / coarse;
  const std::vector<double>& hist = generic_.file().histogram;
  const Eigen::Matrix2d info = chroma.cov.inverse();
  const double k = -0.5 / (config_.width_sd * config_.width_sd);
  for (int rb = 0; rb < bins; ++rb) {
    for (int gb = 0; gb < bins; ++gb) {
      const double p = hist[static_cast<std::size_t>(rb / factor) * coarse + gb / factor];
      uint8_t& v = table_.at(rb, gb);
      if (p <= 0.0) {
        v = 0;
        continue;
      }
      const Eigen::Vector2d d((rb + 0.5) / bins - chroma.mean.x(),
                              (gb + 0.5) / bins - chroma.mean.y());
      const double w = std::max(config_.weight_floor, std::exp(k * d.dot(info * d)));
      v = static_cast<uint8_t>(std::lround(std::clamp(p * w, 0.0, 1.0) * 255.0));
    }
  }
}

float AdaptiveSkinModel::probability(int b, int g, int r) const {
  if (!adapted_) return generic_.probability(b, g, r);
  return table_.lookup(b, g, r) / 255.0f;
}

void AdaptiveSkinModel::back_project(const cv::Mat& bgr, cv::Mat& out) const {
  if (!adapted_) {
    generic_.back_project(bgr, out);
    return;
  }
  table_.back_project(bgr, out, "AdaptiveSkinModel::back_project");
}

}  // namespace hmc::cues
