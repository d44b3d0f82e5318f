// The live view on an ephemeral loopback port: addresses, /status.json, the page, the MJPEG
// stream's frames, GET-only, and a stalled client that must never hold push() back.
#include "pipeline/live_view/live_view.h"

#include <arpa/inet.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <condition_variable>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

namespace hmc::pipeline {
namespace {

using namespace std::chrono_literals;

LiveViewAddress any_loopback_port() { return LiveViewAddress::parse("127.0.0.1:0"); }

/// A 320x240 picture with smooth shading and a few shapes, easy to recognise after JPEG.
cv::Mat test_image(int shift) {
  cv::Mat image(240, 320, CV_8UC3);
  for (int y = 0; y < image.rows; ++y) {
    for (int x = 0; x < image.cols; ++x) {
      image.at<cv::Vec3b>(y, x) =
          cv::Vec3b(static_cast<uchar>(x * 255 / 320), static_cast<uchar>(y * 255 / 240), 90);
    }
  }
  cv::rectangle(image, cv::Rect(40 + shift, 60, 80, 50), cv::Scalar(0, 0, 255), cv::FILLED);
  cv::circle(image, cv::Point(220, 150 - shift), 30, cv::Scalar(255, 255, 255), cv::FILLED);
  return image;
}

TEST(LiveViewAddress, BarePortBindsLoopbackAndOtherHostsMustBeNamed) {
  LiveViewAddress a = LiveViewAddress::parse("8080");
  EXPECT_EQ(a.host, "127.0.0.1");
  EXPECT_EQ(a.port, 8080);
  EXPECT_TRUE(a.loopback);
  a = LiveViewAddress::parse(":9000");
  EXPECT_EQ(a.host, "127.0.0.1");
  EXPECT_EQ(a.port, 9000);
  a = LiveViewAddress::parse("localhost:81");
  EXPECT_EQ(a.host, "127.0.0.1");
  a = LiveViewAddress::parse("0.0.0.0:8080");
  EXPECT_EQ(a.host, "0.0.0.0");
  EXPECT_FALSE(a.loopback);
  a = LiveViewAddress::parse("[::1]:8080");
  EXPECT_EQ(a.host, "::1");
  EXPECT_TRUE(a.loopback);
  EXPECT_EQ(a.to_string(), "[::1]:8080");
  for (const char* bad : {"", "robot:8080", "127.0.0.1:", "127.0.0.1:70000", "127.0.0.1:80x",
                          "::1:80", "[::1]80", "1.2.3:80"}) {
    try {
      LiveViewAddress::parse(bad);
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(std::string("'") + bad + "'"), std::string::npos)
          << e.what();
    }
  }
}

TEST(LiveView, PortInUseIsAClearError) {
  LiveView first(any_loopback_port());
  LiveViewAddress same = any_loopback_port();
  same.port = first.port();
  try {
    LiveView second(same);
    FAIL() << "a second view bound the same port";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("address already in use"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(same.to_string()), std::string::npos) << e.what();
  }
}

TEST(LiveView, ServesStatusJsonAndThePage) {
  LiveView view(any_loopback_port());
  EXPECT_FALSE(view.wants_frames());
  LiveStatus s;
  s.seq = 42;
  s.status = pf::TrackStatus::kTracking;
  s.fps = 29.5;
  s.latency_p50_ms = 12.5;
  s.latency_p95_ms = 20.0;
  s.latency_p99_ms = 31.0;
  s.frames_in = 50;
  s.frames_processed = 43;
  s.frames_dropped = 7;
  s.frames_failed = 0;
  s.ess = 111.0;
  for (int j = 0; j < model::kJointCount; ++j) s.spread_m[j] = 0.01 * (j + 1);
  view.push(s, nullptr);

  httplib::Client client("127.0.0.1", view.port());
  const httplib::Result r = client.Get("/status.json");
  ASSERT_TRUE(r) << httplib::to_string(r.error());
  EXPECT_EQ(r->status, 200);
  EXPECT_NE(r->get_header_value("Content-Type").find("application/json"), std::string::npos);
  const nlohmann::json j = nlohmann::json::parse(r->body);
  EXPECT_EQ(j.at("seq"), 42);
  EXPECT_EQ(j.at("status"), "tracking");
  EXPECT_DOUBLE_EQ(j.at("fps").get<double>(), 29.5);
  EXPECT_DOUBLE_EQ(j.at("latency_ms").at("p50").get<double>(), 12.5);
  EXPECT_DOUBLE_EQ(j.at("latency_ms").at("p95").get<double>(), 20.0);
  EXPECT_DOUBLE_EQ(j.at("latency_ms").at("p99").get<double>(), 31.0);
  EXPECT_EQ(j.at("frames_dropped"), 7);
  EXPECT_EQ(j.at("frames_in"), 50);
  EXPECT_EQ(j.at("frames_processed"), 43);
  ASSERT_EQ(j.at("spread_m").size(), static_cast<std::size_t>(model::kJointCount));
  for (int i = 0; i < model::kJointCount; ++i) {
    EXPECT_DOUBLE_EQ(j.at("spread_m").at(std::string(model::kJointNames[i])).get<double>(),
                     0.01 * (i + 1));
  }
  EXPECT_EQ(j.at("view").at("frames_pushed"), 0);

  const httplib::Result page = client.Get("/");
  ASSERT_TRUE(page);
  EXPECT_EQ(page->status, 200);
  EXPECT_NE(page->get_header_value("Content-Type").find("text/html"), std::string::npos);
  EXPECT_NE(page->body.find("<img id=\"overlay\" src=\"/stream.mjpg\""), std::string::npos);
  EXPECT_NE(page->body.find("/status.json"), std::string::npos);
  EXPECT_EQ(client.Get("/nothing")->status, 404);
}

TEST(LiveView, IsReadOnly) {
  LiveView view(any_loopback_port());
  httplib::Client client("127.0.0.1", view.port());
  const httplib::Result post = client.Post("/status.json", "{}", "application/json");
  ASSERT_TRUE(post);
  EXPECT_EQ(post->status, 405);
  EXPECT_EQ(post->get_header_value("Allow"), "GET");
  EXPECT_EQ(client.Put("/", "x", "text/plain")->status, 405);
  EXPECT_EQ(client.Delete("/")->status, 405);
  EXPECT_EQ(client.Post("/stream.mjpg")->status, 405);
}

/// Splits an MJPEG body into its JPEG parts (Content-Length framed).
std::vector<std::string> jpeg_parts(const std::string& body) {
  std::vector<std::string> parts;
  std::size_t at = 0;
  while (true) {
    const std::size_t boundary = body.find("--hmcframe\r\n", at);
    if (boundary == std::string::npos) break;
    const std::size_t length_at = body.find("Content-Length: ", boundary);
    const std::size_t data_at = body.find("\r\n\r\n", boundary);
    if (length_at == std::string::npos || data_at == std::string::npos) break;
    const std::size_t length = std::stoul(body.substr(length_at + 16));
    if (data_at + 4 + length > body.size()) break;
    parts.push_back(body.substr(data_at + 4, length));
    at = data_at + 4 + length;
  }
  return parts;
}

TEST(LiveView, MjpegStreamDeliversThePushedFrames) {
  LiveView view(any_loopback_port());
  std::string body;
  std::mutex mutex;
  std::condition_variable got_part;
  std::size_t parts_seen = 0;
  std::thread reader([&] {
    httplib::Client client("127.0.0.1", view.port());
    client.set_read_timeout(10, 0);
    client.Get("/stream.mjpg", [&](const char* data, std::size_t n) {
      std::lock_guard<std::mutex> lock(mutex);
      body.append(data, n);
      parts_seen = jpeg_parts(body).size();
      got_part.notify_all();
      return parts_seen < 2;  // two frames, then hang up
    });
  });
  ASSERT_TRUE(view.wait_for_viewers(1, 10s)) << "the stream client never connected";
  EXPECT_TRUE(view.wants_frames());
  const cv::Mat first = test_image(0);
  const cv::Mat second = test_image(40);
  view.push(LiveStatus{}, &first);
  // The second frame goes in once the first has arrived, so that both are streamed.
  {
    std::unique_lock<std::mutex> lock(mutex);
    ASSERT_TRUE(got_part.wait_for(lock, 10s, [&] { return parts_seen >= 1; }));
  }
  view.push(LiveStatus{}, &second);
  reader.join();

  const std::vector<std::string> parts = jpeg_parts(body);
  ASSERT_EQ(parts.size(), 2u) << body.size() << " bytes received";
  const cv::Mat expected[2] = {first, second};
  for (int i = 0; i < 2; ++i) {
    const std::vector<uchar> bytes(parts[i].begin(), parts[i].end());
    const cv::Mat decoded = cv::imdecode(bytes, cv::IMREAD_COLOR);
    ASSERT_FALSE(decoded.empty()) << "part " << i << " is not a JPEG";
    ASSERT_EQ(decoded.size(), expected[i].size());
    cv::Mat diff;
    cv::absdiff(decoded, expected[i], diff);
    EXPECT_LT(cv::mean(diff)[0], 4.0) << "part " << i << " is not the pushed image";
    // And not the other one: the shapes moved by 40 px.
    cv::absdiff(decoded, expected[1 - i], diff);
    EXPECT_GT(cv::mean(diff)[0] + cv::mean(diff)[2], 4.0);
  }
  // The server thread counts a frame after its last byte went out, which the client may read
  // first.
  EXPECT_TRUE(view.wait_for_frames_sent(2, 10s));
  EXPECT_EQ(view.stats().frames_sent, 2u);
  EXPECT_EQ(view.stats().frames_dropped, 0u);

  // A single JPEG for pages that refresh an image: the latest frame.
  httplib::Client client("127.0.0.1", view.port());
  const httplib::Result jpeg = client.Get("/frame.jpg");
  ASSERT_TRUE(jpeg);
  EXPECT_EQ(jpeg->status, 200);
  const cv::Mat decoded =
      cv::imdecode(std::vector<uchar>(jpeg->body.begin(), jpeg->body.end()), cv::IMREAD_COLOR);
  ASSERT_EQ(decoded.size(), second.size());
  cv::Mat diff;
  cv::absdiff(decoded, second, diff);
  EXPECT_LT(cv::mean(diff)[0], 4.0);
}

// A client that asks for the stream and then never reads: the server's thread blocks on the
// full socket, and push() must go on taking frames at once, dropping what nobody takes.
TEST(LiveView, StalledClientNeverBlocksPush) {
  LiveView view(any_loopback_port());
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  ASSERT_GE(fd, 0);
  const int small = 4096;  // a tiny receive window fills after a few kB
  ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &small, sizeof(small));
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<uint16_t>(view.port()));
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  ASSERT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a)), 0);
  const std::string request = "GET /stream.mjpg HTTP/1.1\r\nHost: test\r\n\r\n";
  ASSERT_EQ(::send(fd, request.data(), request.size(), 0), static_cast<ssize_t>(request.size()));
  ASSERT_TRUE(view.wait_for_viewers(1, 10s));

  // Noise compresses badly, so each JPEG is tens of kB and the socket fills at once.
  cv::Mat noise(240, 320, CV_8UC3);
  cv::RNG rng(7);
  constexpr int kPushes = 1000;
  for (int i = 0; i < kPushes; ++i) {
    rng.fill(noise, cv::RNG::UNIFORM, 0, 256);
    view.push(LiveStatus{}, &noise);
  }
  const LiveViewStats s = view.stats();
  EXPECT_EQ(s.frames_pushed, static_cast<uint64_t>(kPushes));
  // Every push returned; the frames the stalled server could not take were dropped, not queued.
  EXPECT_GE(s.frames_dropped, static_cast<uint64_t>(kPushes * 9 / 10)) << s.frames_sent << " sent";
  EXPECT_LE(s.frames_sent + s.frames_dropped, static_cast<uint64_t>(kPushes));
  EXPECT_EQ(s.viewers, 1);

  // The status stays current for other clients while the stalled one blocks its thread.
  LiveStatus status;
  status.seq = 999;
  view.push(status, nullptr);
  httplib::Client client("127.0.0.1", view.port());
  const httplib::Result r = client.Get("/status.json");
  ASSERT_TRUE(r);
  EXPECT_EQ(nlohmann::json::parse(r->body).at("seq"), 999);
  ::close(fd);
}

}  // namespace
}  // namespace hmc::pipeline
