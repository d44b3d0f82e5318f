// The tracker's outputs outside poses.jsonl, seen from the outside: the --overlay video decoded
// again with OpenCV (the drawn model is where the projector puts it, frame after frame), the
// PNG directory pixel for pixel, and the --publish UDP datagrams received by a real socket.
#include <arpa/inet.h>
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <vector>

#include "../common/temp_dir.h"
#include "model/body_model.h"
#include "model/calibration.h"
#include "model/projector.h"
#include "model/stereo_rig.h"
#include "pipeline/tracker/overlay_writer.h"
#include "pipeline/tracker/pose_output.h"

namespace hmc::pipeline {
namespace {

constexpr int kWidth = 320;
constexpr int kHeight = 240;
// Rows of the status label (top-left corner); the model is looked for below it.
constexpr int kLabelRows = 20;

class OverlayTest : public ::testing::Test {
 protected:
  OverlayTest()
      : rig_(model::default_stereo_calibration(), cv::Size(kWidth, kHeight)),
        projector_(model_, rig_),
        background_(kHeight, kWidth, CV_8UC3, cv::Scalar(60, 50, 40)) {}

  /// The model standing 2.5 m away, `x_m` to the side.
  model::Pose pose_at(double x_m) const {
    model::State x = model_.neutral_state(2.5);
    x[model::kTorsoX] += x_m;
    return model_.pose(x);
  }

  /// Pixels that differ from the background by more than the JPEG noise, below the label.
  cv::Mat drawn(const cv::Mat& image) const {
    cv::Mat diff, grey, mask;
    cv::absdiff(image, background_, diff);
    cv::cvtColor(diff, grey, cv::COLOR_BGR2GRAY);
    cv::threshold(grey, mask, 40, 255, cv::THRESH_BINARY);
    mask.rowRange(0, kLabelRows).setTo(0);
    return mask;
  }

  static cv::Point2d centroid(const cv::Mat& mask) {
    const cv::Moments m = cv::moments(mask, true);
    return m.m00 > 0 ? cv::Point2d(m.m10 / m.m00, m.m01 / m.m00) : cv::Point2d(-1, -1);
  }

  model::BodyModel model_;
  model::StereoRig rig_;
  model::Projector projector_;
  cv::Mat background_;
};

// The video decodes to as many frames as were written, and each shows the model where the
// painter drew it: the drawn pixels' centroid within a few pixels of the exact picture's (the
// codec is lossy), the head circle around the projected head, and the model moving across
// the image with the pose, in frame order.
TEST_F(OverlayTest, VideoDecodesToTheDrawnModelFrameByFrame) {
  test_support::TempDir tmp("hmc_outputs_");
  const std::filesystem::path file = tmp.path() / "overlay.avi";
  const std::vector<double> offsets{-0.4, -0.2, 0.0, 0.2, 0.4};
  const Eigen::Isometry3d T_W_C = rig_.T_W_C(0.0, 0.0);
  std::vector<cv::Point2d> want;
  std::vector<cv::Point2d> heads;
  {
    OverlayWriter writer(file, projector_, 30.0);
    OverlayPainter painter(projector_);
    model::ModelView view;
    for (std::size_t k = 0; k < offsets.size(); ++k) {
      const model::Pose pose = pose_at(offsets[k]);
      writer.write(k, background_, pose, T_W_C, pf::TrackStatus::kTracking, 29.5);
      want.push_back(centroid(
          drawn(painter.draw(k, background_, pose, T_W_C, pf::TrackStatus::kTracking, 29.5))));
      projector_.project(pose, T_W_C, model::PartMask::kFullBody, view);
      heads.emplace_back(view.cameras[0].head.x(), view.cameras[0].head.y());
    }
    writer.close();
  }
  ASSERT_TRUE(std::filesystem::exists(file));
  cv::VideoCapture video(file.string());
  ASSERT_TRUE(video.isOpened()) << file;
  std::vector<cv::Mat> frames;
  for (cv::Mat f; video.read(f);) frames.push_back(f.clone());
  ASSERT_EQ(frames.size(), offsets.size());
  for (std::size_t k = 0; k < frames.size(); ++k) {
    SCOPED_TRACE(k);
    ASSERT_EQ(frames[k].size(), cv::Size(kWidth, kHeight));
    const cv::Mat mask = drawn(frames[k]);
    ASSERT_GT(cv::countNonZero(mask), 100) << "no model drawn";
    const cv::Point2d got = centroid(mask);
    EXPECT_LT(cv::norm(got - want[k]), 3.0) << got << " vs " << want[k];
    // The white head circle (radius 4) is there, around the projected head (a pixel of slack
    // for the codec).
    const cv::Point head(static_cast<int>(std::lround(heads[k].x)),
                         static_cast<int>(std::lround(heads[k].y)));
    ASSERT_TRUE(cv::Rect(5, kLabelRows + 5, kWidth - 10, kHeight - kLabelRows - 10).contains(head));
    cv::Mat ring = cv::Mat::zeros(mask.size(), CV_8U), near;
    cv::circle(ring, head, 4, cv::Scalar(255), 1);
    cv::dilate(mask, near, cv::Mat::ones(3, 3, CV_8U));
    EXPECT_GE(cv::countNonZero(ring & near), 0.9 * cv::countNonZero(ring));
    // Far from the model the background is untouched.
    EXPECT_EQ(cv::countNonZero(mask.colRange(0, 10)), 0);
    if (k > 0) {
      EXPECT_GT(got.x, centroid(drawn(frames[k - 1])).x + 5.0) << "frames out of order";
    }
  }
  // The status label is drawn in the corner.
  cv::Mat diff;
  cv::absdiff(frames[0].rowRange(0, kLabelRows), background_.rowRange(0, kLabelRows), diff);
  EXPECT_GT(cv::norm(diff, cv::NORM_L1), 1000.0);
}

// A directory gets one lossless PNG per frame, named by seq: exactly the painter's picture.
TEST_F(OverlayTest, DirectoryHoldsThePaintersPicturesNamedBySeq) {
  test_support::TempDir tmp("hmc_outputs_");
  const std::filesystem::path dir = tmp.path() / "overlay";
  const Eigen::Isometry3d T_W_C = rig_.T_W_C(0.0, 0.0);
  OverlayWriter writer(dir, projector_, 30.0);
  OverlayPainter painter(projector_);
  const std::vector<uint64_t> seqs{7, 8, 123};
  for (const uint64_t seq : seqs) {
    writer.write(seq, background_, pose_at(0.1), T_W_C, pf::TrackStatus::kSearching, 12.0);
  }
  writer.close();
  for (const uint64_t seq : seqs) {
    const std::filesystem::path png = dir / fmt::format("{:06d}.png", seq);
    const cv::Mat got = cv::imread(png.string(), cv::IMREAD_COLOR);
    ASSERT_FALSE(got.empty()) << png;
    const cv::Mat& want =
        painter.draw(seq, background_, pose_at(0.1), T_W_C, pf::TrackStatus::kSearching, 12.0);
    EXPECT_EQ(cv::norm(got, want, cv::NORM_INF), 0.0) << png;
    EXPECT_GT(cv::countNonZero(drawn(got)), 100) << png;
  }
  EXPECT_EQ(std::distance(std::filesystem::directory_iterator(dir),
                          std::filesystem::directory_iterator()),
            static_cast<std::ptrdiff_t>(seqs.size()));
}

/// A UDP socket on 127.0.0.1 at a port the kernel picks.
class UdpReceiver {
 public:
  UdpReceiver() {
    fd_ = ::socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    a.sin_port = 0;
    if (fd_ < 0 || ::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) return;
    socklen_t len = sizeof a;
    if (::getsockname(fd_, reinterpret_cast<sockaddr*>(&a), &len) == 0) port_ = ntohs(a.sin_port);
  }
  ~UdpReceiver() {
    if (fd_ >= 0) ::close(fd_);
  }
  UdpReceiver(const UdpReceiver&) = delete;
  UdpReceiver& operator=(const UdpReceiver&) = delete;

  int port() const { return port_; }
  /// The next datagram, or false after `timeout_ms` without one (a bound on a hang only).
  bool receive(std::string& out, int timeout_ms = 10'000) {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, timeout_ms) != 1) return false;
    out.resize(65536);
    const ssize_t n = ::recv(fd_, out.data(), out.size(), 0);
    if (n < 0) return false;
    out.resize(static_cast<std::size_t>(n));
    return true;
  }
  /// Whether a datagram is waiting.
  bool pending() {
    pollfd p{fd_, POLLIN, 0};
    return ::poll(&p, 1, 0) == 1;
  }

 private:
  int fd_ = -1;
  int port_ = 0;
};

// Every pose sent is received, whole (one JSON object per datagram, as written to
// poses.jsonl), in order, and nothing else.
TEST(UdpPublisher, ARealSocketReceivesEveryDatagram) {
  UdpReceiver rx;
  ASSERT_GT(rx.port(), 0);
  UdpPublisher publisher(fmt::format("udp://127.0.0.1:{}", rx.port()));
  constexpr int kPoses = 300;
  // Received in batches that fit the socket's default buffer, so none can be dropped there.
  constexpr int kBatch = 20;
  fmt::memory_buffer json;
  std::vector<std::string> sent;
  int received = 0;
  for (int i = 0; i < kPoses; ++i) {
    PoseRecord r;
    r.seq = static_cast<uint64_t>(1000 + i);
    r.t_device_ns = 1'000'000'000LL + i * 33'333'333LL;
    r.status = i % 3 == 0 ? pf::TrackStatus::kSearching : pf::TrackStatus::kTracking;
    r.pan_rad = 0.001 * i;
    for (int j = 0; j < model::kJointCount; ++j) r.joints[j] = Eigen::Vector3d(0.01 * i, j, 2.5);
    format_pose_json(r, json);
    publisher.send(json);
    sent.emplace_back(json.data(), json.size());
    if (sent.size() % kBatch == 0 || i + 1 == kPoses) {
      for (std::string got; received < static_cast<int>(sent.size()); ++received) {
        ASSERT_TRUE(rx.receive(got)) << "datagram " << received << " never came";
        ASSERT_EQ(got, sent[static_cast<std::size_t>(received)]) << "datagram " << received;
        const nlohmann::json j = nlohmann::json::parse(got);
        EXPECT_EQ(j["seq"].get<int>(), 1000 + received);
      }
    }
  }
  EXPECT_EQ(received, kPoses);
  EXPECT_FALSE(rx.pending());
  EXPECT_EQ(publisher.sent(), static_cast<uint64_t>(kPoses));
  EXPECT_EQ(publisher.failed(), 0u);
}

// A datagram UDP cannot carry (over 64 KiB) is counted as failed, not thrown, and the next
// pose goes out as usual.
TEST(UdpPublisher, AnUnsendableDatagramIsCountedNotThrown) {
  UdpReceiver rx;
  ASSERT_GT(rx.port(), 0);
  UdpPublisher publisher(fmt::format("udp://127.0.0.1:{}", rx.port()));
  fmt::memory_buffer huge;
  huge.append(std::string(70'000, 'x'));
  EXPECT_NO_THROW(publisher.send(huge));
  EXPECT_EQ(publisher.failed(), 1u);
  fmt::memory_buffer json;
  format_pose_json(PoseRecord{}, json);
  publisher.send(json);
  std::string got;
  ASSERT_TRUE(rx.receive(got));
  EXPECT_EQ(got, std::string(json.data(), json.size()));
  EXPECT_EQ(publisher.sent(), 1u);
}

}  // namespace
}  // namespace hmc::pipeline
