// --overlay: the processed left images with the estimated model drawn on them (occluding
// contours per segment, head and hands), status and fps in the top-left corner, like the
// paper's Fig. 1. A path ending in .avi, .mp4 or .mkv is written as a video through
// cv::VideoWriter; any other path is a directory of PNGs named by seq (000123.png).
// OverlayPainter draws the same picture into its own canvas, for --overlay and the live view.
// Units: pixels of the processed image.
// Thread-safety: thread-compatible (the tracker's overlay stage; the view stage has its own
// painter). The canvas and the model view are allocated once; the PNG/video encoders allocate
// inside OpenCV.
#pragma once

#include <filesystem>
#include <memory>
#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include "model/body_model.h"
#include "model/projector.h"
#include "pf/core/track_status.h"

namespace hmc::pipeline {

/// Draws the estimated model, status and fps over a copy of the processed left image.
class OverlayPainter {
 public:
  /// `projector` must outlive the painter.
  explicit OverlayPainter(const model::Projector& projector);

  /// Draws `pose` (seen with the head at T_W_C) over `left` (BGR or grey); returns the canvas,
  /// valid until the next call. An empty `left` gives an empty canvas.
  const cv::Mat& draw(uint64_t seq, const cv::Mat& left, const model::Pose& pose,
                      const Eigen::Isometry3d& T_W_C, pf::TrackStatus status, double fps);

 private:
  const model::Projector& projector_;
  cv::Mat canvas_;
  std::unique_ptr<model::ModelView> view_;  ///< ~10 kB, kept off the stack
};

class OverlayWriter {
 public:
  /// `projector` must outlive the writer. Throws std::runtime_error naming the path when the
  /// directory cannot be created or the video cannot be opened.
  OverlayWriter(const std::filesystem::path& path, const model::Projector& projector, double fps);

  /// Draws `pose` (seen with the head at T_W_C) over `left` and writes the image.
  void write(uint64_t seq, const cv::Mat& left, const model::Pose& pose,
             const Eigen::Isometry3d& T_W_C, pf::TrackStatus status, double fps);
  void close();

 private:
  std::filesystem::path path_;
  OverlayPainter painter_;
  double fps_;
  bool video_ = false;
  cv::VideoWriter writer_;
};

}  // namespace hmc::pipeline
