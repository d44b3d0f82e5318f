// Cue `c`, colour histograms (paper IV-A.1). Regions of interest sit on the middle of the
// torso, upper arms and forearms of the projected model (left camera). A ROI's histogram is
// over normalised (r, g) chromaticity, kChromaBins x kChromaBins bins plus one bin for pixels
// too dark to have a reliable chromaticity, sampled on a fixed grid inside the ROI (an
// oriented rectangle along the segment axis). Reference histograms are learnt from the
// estimate on the first frame where the track is locked (ColourPrepare::learn_reference).
// Per particle: D = mean Bhattacharyya distance sqrt(1 - sum sqrt(p q)) over the ROIs that have
// a reference and enough samples inside the image (torso only for the torso+head mask),
// unitless in [0, 1]. Without a reference the cue is absent.
// Thread-safety: ColourPrepare is stateful (the reference) and runs on one thread at a time;
// learn_reference/clear_reference must not run while process() runs. colour_score is pure,
// thread-safe and allocation-free.
#pragma once

#include <array>
#include <opencv2/core.hpp>
#include <optional>

#include "core/config.h"
#include "cues/preprocess/preprocessed_frame.h"
#include "model/projector.h"

namespace hmc::cues {

inline constexpr int kChromaBins = 8;
inline constexpr int kColourBins = kChromaBins * kChromaBins + 1;  ///< last bin: too dark
inline constexpr int kColourRoiCount = 5;
/// The segments carrying a ROI, in ROI order.
inline constexpr std::array<int, kColourRoiCount> kColourRoiSegments{
    model::kTorsoSeg, model::kUpperArmL, model::kForearmL, model::kUpperArmR, model::kForearmR};

using ColourHistogram = std::array<float, kColourBins>;

struct ColourConfig {
  /// Standard deviation of D (Bhattacharyya distance), unitless.
  double sigma = 0.15;
  /// Pixels with R+G+B below this go to the dark bin, grey levels summed over channels.
  int min_sum = 60;
  /// Sampling grid per ROI: points along the axis and across it, count.
  int samples_along = 8;
  int samples_across = 5;
  /// ROI length as a fraction of the projected segment, centred on its middle, unitless.
  double length_fraction = 0.5;
  /// ROI half-width as a fraction of the projected half-width, unitless.
  double width_fraction = 0.7;
  /// A ROI counts only when at least this fraction of its samples lies inside the image.
  double min_inside_fraction = 0.5;

  template <typename Archive>
  void serialize(Archive& a) {
    a("sigma", sigma, config::Range{0.001, 10.0});
    a("min_sum", min_sum, config::Range{0, 765});
    a("samples_along", samples_along, config::Range{1, 64});
    a("samples_across", samples_across, config::Range{1, 64});
    a("length_fraction", length_fraction, config::Range{0.05, 1.0});
    a("width_fraction", width_fraction, config::Range{0.05, 1.5});
    a("min_inside_fraction", min_inside_fraction, config::Range{0.0, 1.0});
  }
};

/// Measurement of cue `c` for one frame.
struct ColourMeasurement {
  cv::Mat bins;  ///< CV_8UC1: colour bin of each pixel of the processed left image
  std::array<ColourHistogram, kColourRoiCount> reference{};
  std::array<bool, kColourRoiCount> has_reference{};
  ColourConfig config;
  bool valid = false;

  bool available() const {
    if (!valid) return false;
    for (const bool h : has_reference) {
      if (h) return true;
    }
    return false;
  }
};

class ColourPrepare {
 public:
  explicit ColourPrepare(const ColourConfig& config = {});
  /// Quantises the processed left image and attaches the current reference. Throws
  /// std::invalid_argument for bad input (see check_preprocessed).
  void process(const PreprocessedFrame& in, ColourMeasurement& out);
  /// Learns the reference histograms from the locked estimate `view` on measurement `m`
  /// (from process() of the same frame). ROIs mostly outside the image stay without reference.
  /// Returns the number of ROIs learnt.
  int learn_reference(const model::ModelView& view, const ColourMeasurement& m);
  void clear_reference();
  bool has_reference() const;

 private:
  ColourConfig config_;
  std::array<ColourHistogram, kColourRoiCount> reference_{};
  std::array<bool, kColourRoiCount> has_reference_{};
};

/// Histogram of ROI `roi` (index into kColourRoiSegments) of `view` on `m.bins`, normalised to
/// sum 1. Returns false when too few samples fall inside the image or the segment is not
/// projected.
bool colour_roi_histogram(const model::ModelView& view, const ColourMeasurement& m, int roi,
                          ColourHistogram& out);

/// Bhattacharyya distance sqrt(1 - sum_i sqrt(p_i q_i)) of two normalised histograms.
float bhattacharyya_distance(const ColourHistogram& p, const ColourHistogram& q);

/// D for cue `c`, or nothing when the cue is absent.
std::optional<float> colour_score(const model::ModelView& view, const ColourMeasurement& m);

}  // namespace hmc::cues
