// Cue `ed`, moving edges (paper IV-A.2). Per frame: Canny on the processed left grey image,
// optionally kept only where the motion mask says "moving", then a truncated Euclidean
// distance transform I_ED (px). Per particle: D = mean of I_ED at the model's visible contour
// points in the left camera (px); contour points outside the image count as the truncation.
// Thread-safety: EdgePrepare is stateful (motion history) and runs on one thread at a time;
// edge_score is pure, thread-safe and allocation-free, and reads an EdgeMeasurement that must
// not change while scores run.
#pragma once

#include <opencv2/core.hpp>

#include "core/config.h"
#include "cues/preprocess/motion_mask.h"
#include "cues/preprocess/preprocessed_frame.h"
#include "cues/preprocess/sample.h"
#include "model/projector.h"

namespace hmc::cues {

struct EdgeConfig {
  /// Standard deviation of D in exp(-D^2 / 2 sigma^2), px.
  double sigma = 3.0;
  /// Canny hysteresis thresholds on the 3x3-blurred grey image, grey levels.
  double canny_low = 40.0;
  double canny_high = 100.0;
  /// Keep only edges where the motion mask is set.
  bool use_motion_mask = true;
  /// The motion mask of use_motion_mask, on the left grey image.
  MotionMaskConfig motion;
  /// I_ED is truncated here: an edge farther than this is as bad as none, px.
  double truncate_px = 20.0;

  template <typename Archive>
  void serialize(Archive& a) {
    a("sigma", sigma, config::Range{0.01, 1000.0});
    a("canny_low", canny_low, config::Range{0.0, 1000.0});
    a("canny_high", canny_high, config::Range{0.0, 1000.0});
    a("use_motion_mask", use_motion_mask);
    a("motion", motion);
    a("truncate_px", truncate_px, config::Range{1.0, 500.0});
  }
  void validate() const {
    if (canny_low > canny_high) {
      throw config::ConfigError(
          "canny_low must not exceed canny_high; lower canny_low or raise canny_high");
    }
  }
};

/// Measurement of cue `ed` for one frame.
struct EdgeMeasurement {
  cv::Mat edges;     ///< CV_8UC1, 255 on (moving) edges
  cv::Mat motion;    ///< CV_8UC1 motion mask used (all 255 when not used)
  cv::Mat distance;  ///< I_ED, CV_32F, px, truncated at `truncate_px`
  float truncate_px = 20.0f;
  bool valid = false;
};

class EdgePrepare {
 public:
  explicit EdgePrepare(const EdgeConfig& config = {});
  /// Throws std::invalid_argument for bad input (see check_preprocessed).
  void process(const PreprocessedFrame& in, EdgeMeasurement& out);
  const EdgeConfig& config() const { return config_; }

 private:
  EdgeConfig config_;
  MotionMask motion_;
  cv::Mat blurred_;
  cv::Mat raw_edges_;
  cv::Mat inverted_;
};

/// D for cue `ed`, px (see the file comment). Returns the truncation when no contour point is
/// visible.
float edge_score(const model::ModelView& view, const EdgeMeasurement& m);

}  // namespace hmc::cues
