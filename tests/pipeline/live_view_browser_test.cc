// The live view in a real browser: headless Chromium loads the page of a real
// `hmc-track --replay REC --realtime --http 127.0.0.1:0` run (a 20-frame hmc-synth recording,
// looped so the run outlasts the browser), takes a screenshot and dumps the DOM. The
// screenshot must show the overlay where the page puts it, and the DOM the status that the
// page's script read from /status.json. Without chromium the test fails: there is no skip.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <httplib.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <condition_variable>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <regex>
#include <string>
#include <thread>
#include <vector>

#include "../common/synthetic_recording.h"

extern char** environ;

namespace {

namespace fs = std::filesystem;
using namespace std::chrono_literals;

const fs::path kRoot = fs::path(::testing::TempDir()) / "hmc_live_view_browser_test";
const std::string kTrack = std::string(HMC_BINARY_DIR) + "/tools/hmc-track";
const std::string kConfig = std::string(HMC_SOURCE_DIR) + "/config/default.yaml";

/// The chromium binary on PATH, or empty.
std::string find_chromium() {
  const char* path = std::getenv("PATH");
  std::string dirs = path ? path : "/usr/bin:/bin";
  std::size_t at = 0;
  while (at <= dirs.size()) {
    const std::size_t end = std::min(dirs.find(':', at), dirs.size());
    const fs::path candidate = fs::path(dirs.substr(at, end - at)) / "chromium";
    if (::access(candidate.c_str(), X_OK) == 0) return candidate.string();
    at = end + 1;
  }
  return {};
}

/// hmc-track as a child process; its stderr (the console log) is read on a thread, so the
/// test can wait for a line without polling.
class TrackProcess {
 public:
  explicit TrackProcess(const std::vector<std::string>& args) {
    int fds[2];
    if (::pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error("pipe");
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, (kRoot / "track.stdout").c_str(),
                                     O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&actions, fds[1], 2);
    std::vector<std::string> argv_s = {kTrack};
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (std::string& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);
    const int rc = posix_spawn(&pid_, kTrack.c_str(), &actions, nullptr, argv.data(), environ);
    posix_spawn_file_actions_destroy(&actions);
    ::close(fds[1]);
    if (rc != 0) {
      ::close(fds[0]);
      throw std::runtime_error("cannot start " + kTrack);
    }
    reader_ = std::thread([this, fd = fds[0]] {
      char buf[4096];
      while (true) {
        const ssize_t n = ::read(fd, buf, sizeof(buf));
        if (n <= 0) break;
        std::lock_guard<std::mutex> lock(mutex_);
        log_.append(buf, static_cast<std::size_t>(n));
        changed_.notify_all();
      }
      ::close(fd);
      std::lock_guard<std::mutex> lock(mutex_);
      closed_ = true;
      changed_.notify_all();
    });
  }
  ~TrackProcess() {
    if (pid_ > 0) stop();
    if (reader_.joinable()) reader_.join();
  }

  /// The first match of `pattern` in the log, waiting up to `timeout`; empty if none.
  std::string wait_for(const std::regex& pattern, std::chrono::seconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    std::smatch m;
    changed_.wait_for(lock, timeout,
                      [&] { return closed_ || std::regex_search(log_, m, pattern); });
    return std::regex_search(log_, m, pattern) ? m.str(m.size() > 1 ? 1 : 0) : std::string();
  }
  std::string log() {
    std::lock_guard<std::mutex> lock(mutex_);
    return log_;
  }
  /// SIGTERM, then the exit code (-1 if it did not exit normally).
  int stop() {
    ::kill(pid_, SIGTERM);
    int status = 0;
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  }

 private:
  pid_t pid_ = -1;
  std::thread reader_;
  std::mutex mutex_;
  std::condition_variable changed_;
  std::string log_;
  bool closed_ = false;
};

/// Runs headless Chromium on `url` with `mode` (--screenshot=FILE or --dump-dom), stdout to
/// `out`; its exit code. The virtual-time budget makes it wait for the page's first
/// /status.json round and the first stream frame, however slow the machine.
int run_chromium(const std::string& chromium, const std::string& mode, const std::string& url,
                 const fs::path& out) {
  const fs::path profile = kRoot / ("profile" + std::to_string(::getpid()));
  fs::remove_all(profile);
  fs::create_directories(profile);
  const std::string cmd =
      "timeout 45 " + chromium +
      " --headless --no-sandbox --disable-gpu --disable-quic --no-first-run"
      " --disable-background-networking --disable-component-update --disable-sync"
      " --user-data-dir=" +
      profile.string() + " --window-size=1024,768 --virtual-time-budget=3000 " + mode + " " + url +
      " > " + out.string() + " 2> " + (kRoot / "chromium.log").string();
  const int status = std::system(cmd.c_str());
  fs::remove_all(profile);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(LiveViewBrowser, ChromiumShowsTheOverlayAndTheStatus) {
  const std::string chromium = find_chromium();
  ASSERT_FALSE(chromium.empty())
      << "chromium is not installed: run tools/install-deps.sh (as root) to install it";
  fs::create_directories(kRoot);
  const fs::path rec =
      hmc::test_support::synthesize(kRoot / "rec20", "--procedural wave --frames 20 --seed 2");
  ASSERT_FALSE(rec.empty()) << "hmc-synth could not generate a sequence";

  TrackProcess track({"--config", kConfig, "--replay", rec.string(), "--out",
                      (kRoot / "out").string(), "--realtime", "--set", "replay.loop=true", "--http",
                      "127.0.0.1:0"});
  const std::string url =
      track.wait_for(std::regex("live view on (http://127\\.0\\.0\\.1:[0-9]+/)"), 30s);
  ASSERT_FALSE(url.empty()) << track.log();
  // A status line means frames have been processed.
  ASSERT_FALSE(track.wait_for(std::regex("status: fps in"), 30s).empty()) << track.log();

  const std::regex host_port("http://([0-9.]+):([0-9]+)/");
  std::smatch m;
  ASSERT_TRUE(std::regex_match(url, m, host_port));
  httplib::Client client(m.str(1), std::stoi(m.str(2)));
  httplib::Result r = client.Get("/status.json");
  ASSERT_TRUE(r);
  nlohmann::json status = nlohmann::json::parse(r->body);
  EXPECT_GT(status.at("frames_processed").get<int>(), 0);
  // Nobody has watched yet, so the tracker has drawn nothing for the view.
  EXPECT_EQ(status.at("view").at("frames_pushed"), 0) << r->body;

  // The expected picture: one overlay frame as the server sends it.
  r = client.Get("/frame.jpg");
  ASSERT_TRUE(r);
  ASSERT_EQ(r->status, 200);
  const cv::Mat frame =
      cv::imdecode(std::vector<uchar>(r->body.begin(), r->body.end()), cv::IMREAD_COLOR);
  ASSERT_FALSE(frame.empty());

  const fs::path shot = kRoot / "screenshot.png";
  fs::remove(shot);
  EXPECT_EQ(run_chromium(chromium, "--screenshot=" + shot.string(), url, kRoot / "shot.out"), 0);
  const fs::path dom_file = kRoot / "dom.html";
  EXPECT_EQ(run_chromium(chromium, "--dump-dom", url, dom_file), 0);
  r = client.Get("/status.json");
  ASSERT_TRUE(r);
  status = nlohmann::json::parse(r->body);
  EXPECT_EQ(track.stop(), 0) << track.log();

  // The screenshot: there, the window's size, not blank.
  ASSERT_TRUE(fs::exists(shot)) << "chromium wrote no screenshot; see " << kRoot / "chromium.log";
  const cv::Mat png = cv::imread(shot.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(png.empty());
  EXPECT_EQ(png.cols, 1024);
  EXPECT_EQ(png.rows, 768);
  cv::Scalar mean, stddev;
  cv::meanStdDev(png, mean, stddev);
  EXPECT_GT(stddev[0] + stddev[1] + stddev[2], 20.0) << "the screenshot is blank";

  // The overlay is on it: the frame, at its own size, matches one place on the page (the
  // person moves between frames, so the match is strong but not exact) ...
  cv::Mat score;
  cv::matchTemplate(png, frame, score, cv::TM_CCOEFF_NORMED);
  double best = 0;
  cv::Point at;
  cv::minMaxLoc(score, nullptr, &best, nullptr, &at);
  EXPECT_GT(best, 0.8) << "the overlay frame (" << frame.cols << "x" << frame.rows
                       << ") is not on the screenshot " << shot;
  // ... and it carries the model's drawing: the label and contours in saturated colours that a
  // rendered grey room and the person's clothes do not have.
  const cv::Mat region = png(cv::Rect(at, frame.size()));
  cv::Mat hsv, drawn;
  cv::cvtColor(region, hsv, cv::COLOR_BGR2HSV);
  cv::inRange(hsv, cv::Scalar(20, 150, 150), cv::Scalar(95, 255, 255), drawn);
  EXPECT_GT(cv::countNonZero(drawn), 30) << "no model drawing (yellow, green, cyan) in the image";

  // The status as the page's script filled it from /status.json.
  std::ifstream in(dom_file);
  const std::string dom((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::smatch field;
  ASSERT_TRUE(std::regex_search(dom, field, std::regex("id=\"status\"[^>]*>([^<]*)<"))) << dom;
  EXPECT_TRUE(field.str(1) == "tracking" || field.str(1) == "searching" || field.str(1) == "lost")
      << "status field: '" << field.str(1) << "'";
  ASSERT_TRUE(std::regex_search(dom, field, std::regex("id=\"seq\"[^>]*>([0-9]+)<"))) << dom;
  ASSERT_TRUE(std::regex_search(dom, field, std::regex("id=\"fps\"[^>]*>([0-9.]+)<"))) << dom;
  EXPECT_GT(std::stod(field.str(1)), 0.0);
  EXPECT_TRUE(std::regex_search(dom, std::regex("id=\"spread_wrist_l\"")))
      << "no per-joint spread rows";
  // The browser's stream made the tracker draw frames for the view and the server send them.
  EXPECT_GT(status.at("view").at("frames_sent").get<int>(), 0) << r->body;
}

}  // namespace
