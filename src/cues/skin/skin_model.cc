#include "cues/skin/skin_model.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>

namespace hmc::cues {

void SkinModelFile::validate() const {
  if (space != "rg") throw config::ConfigError("space must be \"rg\" (got \"" + space + "\")");
  const std::size_t want = static_cast<std::size_t>(bins) * static_cast<std::size_t>(bins);
  if (histogram.size() != want) {
    throw config::ConfigError("histogram must hold bins*bins = " + std::to_string(want) +
                              " values, it holds " + std::to_string(histogram.size()) +
                              "; regenerate the file with hmc-learn-skin");
  }
}

SkinModel SkinModel::load(const std::filesystem::path& file) {
  if (!std::filesystem::exists(file)) {
    throw config::ConfigError("skin model file '" + file.string() +
                              "' does not exist; point the sd/3d cue's skin_model at a file "
                              "written by hmc-learn-skin (config/skin/default.yaml ships one)");
  }
  return SkinModel(config::load<SkinModelFile>(file));
}

ChromaTable::ChromaTable(int bins, int min_sum)
    : bins_(bins),
      min_sum_(std::max(1, min_sum)),
      lut_(static_cast<std::size_t>(bins) * bins, 0),
      recip_(766, 0) {
  for (int s = 1; s < 766; ++s) {
    // c <= s, so c * recip / 2^16 <= bins; the -1 keeps c == s in the last bin.
    recip_[s] = static_cast<uint32_t>((static_cast<uint64_t>(bins) << 16) / s);
    if ((static_cast<uint64_t>(s) * recip_[s]) >> 16 >= static_cast<uint64_t>(bins)) {
      recip_[s] = static_cast<uint32_t>(((static_cast<uint64_t>(bins) << 16) - 1) / s);
    }
  }
}

void ChromaTable::back_project(const cv::Mat& bgr, cv::Mat& out, const char* who) const {
  if (bgr.empty() || bgr.type() != CV_8UC3) {
    throw std::invalid_argument(std::string(who) + ": expected a non-empty BGR8 image");
  }
  out.create(bgr.size(), CV_8UC1);
  for (int y = 0; y < bgr.rows; ++y) {
    const cv::Vec3b* in = bgr.ptr<cv::Vec3b>(y);
    uint8_t* o = out.ptr<uint8_t>(y);
    for (int x = 0; x < bgr.cols; ++x) {
      const int b = in[x][0], g = in[x][1], r = in[x][2];
      const int sum = b + g + r;
      o[x] = sum < min_sum_ ? 0 : lut_[bin_of(r, sum) * bins_ + bin_of(g, sum)];
    }
  }
}

SkinModel::SkinModel(const SkinModelFile& file)
    : file_(config::validated(file)), table_(file_.bins, file_.min_sum) {
  for (int r = 0; r < file_.bins; ++r) {
    for (int g = 0; g < file_.bins; ++g) {
      table_.at(r, g) = static_cast<uint8_t>(std::lround(
          std::clamp(file_.histogram[static_cast<std::size_t>(r) * file_.bins + g], 0.0, 1.0) *
          255.0));
    }
  }
}

SkinModel SkinModel::soriano_locus(int bins, int min_sum) {
  SkinModelFile f;
  f.bins = bins;
  f.min_sum = min_sum;
  f.source =
      "Soriano et al. 2003 skin locus in normalised rg (Pattern Recognition 36(3) 681-690): "
      "g_up = -1.3767 r^2 + 1.0743 r + 0.1452, g_down = -0.776 r^2 + 0.5601 r + 0.1766, "
      "outside (r-0.33)^2+(g-0.33)^2 <= 0.0004, 0.2 < r < 0.6; bin = fraction of its area "
      "inside (8x8 supersampling); written by hmc-learn-skin --locus soriano";
  f.histogram.assign(static_cast<std::size_t>(bins) * bins, 0.0);
  constexpr int kSub = 8;
  for (int rb = 0; rb < bins; ++rb) {
    for (int gb = 0; gb < bins; ++gb) {
      int inside = 0;
      for (int i = 0; i < kSub; ++i) {
        for (int j = 0; j < kSub; ++j) {
          const double r = (rb + (i + 0.5) / kSub) / bins;
          const double g = (gb + (j + 0.5) / kSub) / bins;
          const double g_up = -1.3767 * r * r + 1.0743 * r + 0.1452;
          const double g_down = -0.776 * r * r + 0.5601 * r + 0.1766;
          const double w = (r - 0.33) * (r - 0.33) + (g - 0.33) * (g - 0.33);
          if (g < g_up && g > g_down && w > 0.0004 && r > 0.2 && r < 0.6) ++inside;
        }
      }
      f.histogram[static_cast<std::size_t>(rb) * bins + gb] =
          static_cast<double>(inside) / (kSub * kSub);
    }
  }
  return SkinModel(f);
}

void SkinModel::save(const std::filesystem::path& file) const {
  std::ofstream out(file);
  if (!out) {
    throw std::runtime_error("cannot write skin model '" + file.string() +
                             "'; check the directory exists and is writable");
  }
  out << "# Skin colour model for the sd and 3d cues (hmc::cues::SkinModel).\n"
      << "# P(skin | r, g) over normalised rg chromaticity; row index r, column g.\n"
      << config::dump(file_) << "\n";
  if (!out) throw std::runtime_error("writing skin model '" + file.string() + "' failed");
}

float SkinModel::probability(int b, int g, int r) const { return table_.lookup(b, g, r) / 255.0f; }

void SkinModel::back_project(const cv::Mat& bgr, cv::Mat& out) const {
  table_.back_project(bgr, out, "SkinModel::back_project");
}

SkinLearner::SkinLearner(int bins, int min_sum)
    : bins_(bins),
      min_sum_(min_sum),
      skin_(static_cast<std::size_t>(bins) * bins, 0.0),
      other_(static_cast<std::size_t>(bins) * bins, 0.0) {
  if (bins < 2 || bins > 256) throw std::invalid_argument("SkinLearner: bins must be 2..256");
}

void SkinLearner::add(const cv::Mat& bgr, const cv::Mat& mask) {
  if (bgr.empty() || bgr.type() != CV_8UC3) {
    throw std::invalid_argument("SkinLearner: image must be a non-empty BGR8 image");
  }
  if (mask.size() != bgr.size() || mask.type() != CV_8UC1) {
    throw std::invalid_argument(
        "SkinLearner: mask must be 8-bit single-channel, same size as "
        "its image");
  }
  for (int y = 0; y < bgr.rows; ++y) {
    const cv::Vec3b* in = bgr.ptr<cv::Vec3b>(y);
    const uint8_t* m = mask.ptr<uint8_t>(y);
    for (int x = 0; x < bgr.cols; ++x) {
      const int b = in[x][0], g = in[x][1], r = in[x][2];
      const int sum = b + g + r;
      if (sum < std::max(1, min_sum_)) continue;
      const int rb = std::min(bins_ - 1, r * bins_ / sum);
      const int gb = std::min(bins_ - 1, g * bins_ / sum);
      const std::size_t i = static_cast<std::size_t>(rb) * bins_ + gb;
      if (m[x]) {
        skin_[i] += 1.0;
        skin_total_ += 1.0;
      } else {
        other_[i] += 1.0;
        other_total_ += 1.0;
      }
    }
  }
}

SkinModel SkinLearner::finish(const std::string& source, double pseudo_count) const {
  if (skin_total_ <= 0.0) {
    throw std::runtime_error(
        "SkinLearner: no skin pixel in the masks; check that the masks are "
        "white (non-zero) on skin");
  }
  SkinModelFile f;
  f.bins = bins_;
  f.min_sum = min_sum_;
  f.source = source;
  f.histogram.assign(skin_.size(), 0.0);
  const double n_bins = static_cast<double>(skin_.size());
  double best = 0.0;
  for (std::size_t i = 0; i < skin_.size(); ++i) {
    // Likelihoods p(c|skin), p(c|other) with a pseudo-count; equal priors.
    const double ps = skin_[i] / (skin_total_ + pseudo_count * n_bins);
    const double po = (other_[i] + pseudo_count) / (other_total_ + pseudo_count * n_bins);
    f.histogram[i] = skin_[i] > 0.0 ? ps / (ps + po) : 0.0;
    best = std::max(best, f.histogram[i]);
  }
  if (best > 0.0) {
    for (double& v : f.histogram) v /= best;
  }
  return SkinModel(f);
}

}  // namespace hmc::cues
