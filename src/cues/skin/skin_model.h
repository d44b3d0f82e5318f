// Skin colour model: a 2D histogram over normalised rg chromaticity (r = R/(R+G+B),
// g = G/(R+G+B)), which discards intensity and so tolerates shading and illumination level.
// A bin holds P(skin | chromaticity) in 0..1. Files are YAML (config/skin/*.yaml), written by
// tools/hmc-learn-skin: either learnt from images with skin masks, or derived from the
// published skin locus of Soriano et al. (see soriano_locus()).
// Thread-safety: immutable after construction; back_project is const and reentrant.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "core/config.h"

namespace hmc::cues {

/// The YAML schema of a skin model file.
struct SkinModelFile {
  /// Chrominance space; only "rg" (normalised rg chromaticity) is defined.
  std::string space = "rg";
  /// Bins per chromaticity axis over [0, 1], count.
  int bins = 32;
  /// Pixels with R+G+B below this are too dark for a reliable chromaticity: probability 0.
  int min_sum = 60;
  /// Where the histogram came from (free text, for humans).
  std::string source;
  /// bins*bins values in 0..1, row-major with r as the row index.
  std::vector<double> histogram;

  template <typename Archive>
  void serialize(Archive& a) {
    a("space", space);
    a("bins", bins, config::Range{2, 256});
    a("min_sum", min_sum, config::Range{0, 765});
    a("source", source);
    a("histogram", histogram, config::Range{0.0, 1.0});
  }
  void validate() const;
};

/// A bins x bins table of 8-bit values over normalised chroma (r, g) = (R, G) / (R + G + B),
/// looked up with integer arithmetic only: the tabulated form of SkinModel and of
/// AdaptiveSkinModel (skin_adaptation.h). Value type; lookups are const and thread-safe.
class ChromaTable {
 public:
  /// A zeroed table; `min_sum` is the darkest R + G + B looked up (darker pixels read 0).
  ChromaTable(int bins, int min_sum);
  int bins() const { return bins_; }
  /// The bin of channel value `c` in a pixel of channel sum `sum` (1..765).
  int bin_of(int c, int sum) const { return static_cast<int>((c * recip_[sum]) >> 16); }
  uint8_t& at(int r_bin, int g_bin) {
    return lut_[static_cast<std::size_t>(r_bin) * bins_ + g_bin];
  }
  /// The value of one BGR colour, 0..255 (0 below min_sum).
  uint8_t lookup(int b, int g, int r) const {
    const int sum = b + g + r;
    if (sum < min_sum_) return 0;
    return lut_[static_cast<std::size_t>(bin_of(r, sum)) * bins_ + bin_of(g, sum)];
  }
  /// Every pixel of a BGR8 image looked up into CV_8UC1 `out` (allocated once). Throws
  /// std::invalid_argument naming `who` for an empty or non-BGR8 image.
  void back_project(const cv::Mat& bgr, cv::Mat& out, const char* who) const;

 private:
  int bins_;
  int min_sum_;
  std::vector<uint8_t> lut_;     ///< bins*bins, 0..255, row r, column g
  std::vector<uint32_t> recip_;  ///< (bins << 16) / sum, clamped so a bin index < bins
};

class SkinModel {
 public:
  /// Reads a model file. Throws config::ConfigError naming the file for a missing file, a bad
  /// key, or a histogram of the wrong size.
  static SkinModel load(const std::filesystem::path& file);
  explicit SkinModel(const SkinModelFile& file);

  /// The skin locus of Soriano, Martinkauppi, Huovinen, Laaksonen, "Adaptive skin color
  /// modeling using the skin locus for selecting training pixels", Pattern Recognition 36(3),
  /// 2003: skin lies between g_up(r) = -1.3767 r^2 + 1.0743 r + 0.1452 and
  /// g_down(r) = -0.776 r^2 + 0.5601 r + 0.1766, excluding the near-white disc
  /// (r - 0.33)^2 + (g - 0.33)^2 <= 0.0004; we also keep 0.2 < r < 0.6. Each bin holds the
  /// fraction of its area inside the locus (supersampled 8x8).
  static SkinModel soriano_locus(int bins = 32, int min_sum = 60);

  void save(const std::filesystem::path& file) const;
  const SkinModelFile& file() const { return file_; }

  /// Skin probability of every pixel of a BGR8 image, CV_8UC1 scaled to 0..255, written into
  /// `out` (allocated once). Allocates nothing when `out` has the right size.
  void back_project(const cv::Mat& bgr, cv::Mat& out) const;

  /// Probability of one colour, 0..1.
  float probability(int b, int g, int r) const;

 private:
  SkinModelFile file_;
  ChromaTable table_;
};

/// Accumulates skin and non-skin chromaticity counts from images with masks, then forms
/// P(skin | rg) by Bayes with equal priors and a pseudo-count, normalised so the best bin is 1.
class SkinLearner {
 public:
  explicit SkinLearner(int bins = 32, int min_sum = 60);
  /// `bgr` BGR8; `mask` CV_8UC1 of the same size, non-zero on skin. Throws
  /// std::invalid_argument for mismatched or empty inputs.
  void add(const cv::Mat& bgr, const cv::Mat& mask);
  /// Throws std::runtime_error if no skin pixel was seen.
  SkinModel finish(const std::string& source, double pseudo_count = 1.0) const;
  double skin_pixels() const { return skin_total_; }

 private:
  int bins_;
  int min_sum_;
  std::vector<double> skin_;
  std::vector<double> other_;
  double skin_total_ = 0.0;
  double other_total_ = 0.0;
};

}  // namespace hmc::cues
