#include "pipeline/tracker/overlay_writer.h"

#include <fmt/format.h>

#include <array>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "core/files.h"

namespace hmc::pipeline {

namespace {

bool is_video(const std::filesystem::path& p) {
  const std::string ext = p.extension().string();
  return ext == ".avi" || ext == ".mp4" || ext == ".mkv";
}

const std::array<cv::Scalar, model::kSegmentCount> kSegmentColours{
    cv::Scalar(0, 255, 255), cv::Scalar(255, 255, 0),   cv::Scalar(0, 200, 0),
    cv::Scalar(0, 255, 0),   cv::Scalar(128, 255, 128), cv::Scalar(0, 0, 220),
    cv::Scalar(0, 0, 255),   cv::Scalar(128, 128, 255)};

}  // namespace

OverlayWriter::OverlayWriter(const std::filesystem::path& path, const model::Projector& projector,
                             double fps)
    : path_(path), painter_(projector), fps_(fps > 0 ? fps : 30.0), video_(is_video(path)) {
  if (!video_) {
    std::error_code ec;
    std::filesystem::create_directories(path_, ec);
    if (ec) {
      throw std::runtime_error("--overlay: cannot create the directory " + path_.string() + ": " +
                               ec.message());
    }
  } else {
    if (path_.has_parent_path()) {
      std::error_code ec;
      std::filesystem::create_directories(path_.parent_path(), ec);
    }
    // The video opens at the first frame; an unwritable path would fail every frame instead.
    check_writable(path_, "--overlay video");
  }
}

OverlayPainter::OverlayPainter(const model::Projector& projector)
    : projector_(projector), view_(std::make_unique<model::ModelView>()) {}

const cv::Mat& OverlayPainter::draw(uint64_t seq, const cv::Mat& left, const model::Pose& pose,
                                    const Eigen::Isometry3d& T_W_C, pf::TrackStatus status,
                                    double fps) {
  if (left.empty()) {
    canvas_.release();
    return canvas_;
  }
  if (left.channels() == 3) {
    left.copyTo(canvas_);
  } else {
    cv::cvtColor(left, canvas_, cv::COLOR_GRAY2BGR);
  }
  projector_.project(pose, T_W_C, model::PartMask::kFullBody, *view_);
  const model::CameraView& cam = view_->cameras[0];
  for (int i = 0; i < cam.contour_count; ++i) {
    const cv::Point p(static_cast<int>(cam.contour[i].x()), static_cast<int>(cam.contour[i].y()));
    cv::circle(canvas_, p, 1, kSegmentColours[cam.contour_segment[i] % model::kSegmentCount],
               cv::FILLED);
  }
  for (int s = 0; s < model::kSegmentCount; ++s) {
    const model::SegmentView& sv = cam.segments[s];
    if (!sv.in_front) continue;
    cv::line(canvas_, cv::Point2f(sv.a.x(), sv.a.y()), cv::Point2f(sv.b.x(), sv.b.y()),
             kSegmentColours[s], 1, cv::LINE_AA);
  }
  cv::circle(canvas_, cv::Point2f(cam.head.x(), cam.head.y()), 4, cv::Scalar(255, 255, 255), 1);
  cv::circle(canvas_, cv::Point2f(cam.hand_l.x(), cam.hand_l.y()), 3, cv::Scalar(0, 255, 0), 1);
  cv::circle(canvas_, cv::Point2f(cam.hand_r.x(), cam.hand_r.y()), 3, cv::Scalar(0, 0, 255), 1);
  const std::string label =
      fmt::format("#{} {} {:.1f} fps", seq, pf::track_status_name(status), fps);
  const double scale = canvas_.cols >= 480 ? 0.5 : 0.35;
  cv::putText(canvas_, label, cv::Point(4, 14), cv::FONT_HERSHEY_SIMPLEX, scale,
              cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
  const cv::Scalar colour =
      status == pf::TrackStatus::kTracking ? cv::Scalar(0, 255, 0) : cv::Scalar(0, 200, 255);
  cv::putText(canvas_, label, cv::Point(4, 14), cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1,
              cv::LINE_AA);
  return canvas_;
}

void OverlayWriter::write(uint64_t seq, const cv::Mat& left, const model::Pose& pose,
                          const Eigen::Isometry3d& T_W_C, pf::TrackStatus status, double fps) {
  if (left.empty()) return;
  const cv::Mat& canvas = painter_.draw(seq, left, pose, T_W_C, status, fps);
  if (video_) {
    if (!writer_.isOpened()) {
      const std::string ext = path_.extension().string();
      const int fourcc = ext == ".avi" ? cv::VideoWriter::fourcc('M', 'J', 'P', 'G')
                                       : cv::VideoWriter::fourcc('m', 'p', '4', 'v');
      if (!writer_.open(path_.string(), fourcc, fps_, canvas.size(), true)) {
        throw std::runtime_error("--overlay: cannot open the video " + path_.string() +
                                 " (no encoder for this extension? try .avi or a directory)");
      }
    }
    writer_.write(canvas);
  } else {
    const std::string file = (path_ / fmt::format("{:06d}.png", seq)).string();
    if (!cv::imwrite(file, canvas)) {
      throw std::runtime_error("--overlay: cannot write " + file);
    }
  }
}

void OverlayWriter::close() {
  if (writer_.isOpened()) writer_.release();
}

}  // namespace hmc::pipeline
