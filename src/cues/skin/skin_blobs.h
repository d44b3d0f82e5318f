// Skin blobs in a skin-probability image: threshold, morphological clean-up, connected
// components, then small nearby blobs merged (the paper: "if many small blobs are near enough
// they are merged"). Shared by cues `sd` and `3d`.
// Thread-safety: a SkinBlobDetector owns scratch images; one thread at a time per instance.
#pragma once

#include <Eigen/Core>
#include <array>
#include <opencv2/core.hpp>
#include <vector>

#include "core/config.h"

namespace hmc::cues {

struct SkinBlobConfig {
  /// Skin probability above which a pixel is skin, 0..1. Below one half because the shipped
  /// locus model is nearly binary and its rim bins hold the fraction of the bin inside the
  /// locus, where darker skin tones fall.
  double threshold = 0.25;
  /// Blobs smaller than this after merging are dropped, px^2 (at the processing size).
  int min_area_px = 12;
  /// Blobs smaller than this are merged into a neighbour whose box is within merge_gap_px,
  /// px^2.
  int merge_max_area_px = 60;
  /// Largest gap between bounding boxes for a merge, px.
  int merge_gap_px = 4;
  /// Radius of the opening that removes speckle before labelling, px (0 = none).
  int open_px = 1;
  /// Cut the mask where the normalised (r, g) chromaticity changes by more than this across
  /// two pixels (0 = no cut), unitless: a face touching a skin-coloured poster or door of
  /// another hue (0.36 against 0.29 in r) made one blob whose centroid was neither, and the
  /// face found no stereo partner. Shading barely moves the chromaticity; hue changes do.
  double chroma_cut = 0.04;

  template <typename Archive>
  void serialize(Archive& a) {
    a("threshold", threshold, config::Range{0.0, 1.0});
    a("min_area_px", min_area_px, config::Range{1, 1000000});
    a("merge_max_area_px", merge_max_area_px, config::Range{0, 1000000});
    a("merge_gap_px", merge_gap_px, config::Range{0, 200});
    a("open_px", open_px, config::Range{0, 20});
    a("chroma_cut", chroma_cut, config::Range{0.0, 2.0});
  }
  bool operator==(const SkinBlobConfig&) const = default;
};

/// One skin blob in one image.
struct SkinBlob {
  cv::Rect box;                                        ///< bounding box, px
  Eigen::Vector2f centroid = Eigen::Vector2f::Zero();  ///< centre of mass, px
  float area = 0.0f;                                   ///< pixel count
  Eigen::Vector2f chroma = Eigen::Vector2f::Zero();    ///< mean normalised (r, g) chromaticity
  /// Principal axis of the pixels (unit, image x right, y down) and the half-extents along and
  /// across it of the uniform bar with the same second moments (sqrt(3 * eigenvalue)), px. A
  /// bare forearm and hand make one long blob whose centroid is far from the hand.
  Eigen::Vector2f axis = Eigen::Vector2f(1.0f, 0.0f);
  float half_length_px = 0.0f;
  float half_width_px = 0.0f;
};

/// Up to kMaxBlobs blobs, largest first.
struct SkinBlobs {
  static constexpr int kMaxBlobs = 16;
  std::array<SkinBlob, kMaxBlobs> blobs{};
  int count = 0;
};

class SkinBlobDetector {
 public:
  explicit SkinBlobDetector(const SkinBlobConfig& config = {});
  /// `probability` CV_8UC1 (0..255) and `bgr` the image it came from (for blob colours).
  /// Writes the binary skin mask (CV_8UC1, 255 on kept blobs' pixels before merging) and the
  /// blobs.
  void process(const cv::Mat& probability, const cv::Mat& bgr, cv::Mat& mask, SkinBlobs& out);

 private:
  struct Accum {
    double n = 0, sx = 0, sy = 0, sr = 0, sg = 0, sxx = 0, syy = 0, sxy = 0;
    int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  };
  /// Clears the mask's pixels on a chromaticity edge of `bgr` (SkinBlobConfig::chroma_cut).
  void cut_at_chroma_edges(const cv::Mat& bgr, cv::Mat& mask);
  /// Labels the cut skin pixels with a neighbouring blob and restores the uncut mask.
  void give_back_cut_pixels(cv::Mat& mask);

  SkinBlobConfig config_;
  cv::Mat kernel_;
  cv::Mat cut_;    ///< CV_8UC1 pixels on a chromaticity edge
  cv::Mat uncut_;  ///< CV_8UC1 the mask before the cut
  cv::Mat labels_;
  cv::Mat stats_;
  cv::Mat centroids_;
  std::vector<Accum> accum_;
};

}  // namespace hmc::cues
