#include "drivers/recording/replay_source.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "core/clock.h"
#include "core/config.h"

namespace hmc::drivers {
namespace {

namespace fs = std::filesystem;

constexpr int64_t kDefaultPeriodNs = 33'333'333;  // one frame at 30 fps, for 1-frame loops
// Realtime replay waits through gaps between frames up to this long, recorded time.
constexpr int64_t kMaxPacedGapNs = 5'000'000'000;

struct PngHeader {
  bool ok = false;        ///< signature and IHDR present
  bool complete = false;  ///< ends with the IEND chunk (not truncated)
  int width = 0;
  int height = 0;
  int colour_type = 0;
};

uint32_t be32(const unsigned char* p) {
  return (uint32_t{p[0]} << 24) | (uint32_t{p[1]} << 16) | (uint32_t{p[2]} << 8) | uint32_t{p[3]};
}

// Every PNG ends with an empty IEND chunk: length 0, "IEND", CRC AE 42 60 82.
constexpr unsigned char kPngTrailer[12] = {0, 0, 0, 0, 'I', 'E', 'N', 'D', 0xae, 0x42, 0x60, 0x82};

bool has_png_trailer(const unsigned char* data, std::size_t size) {
  return size >= sizeof kPngTrailer &&
         std::memcmp(data + size - sizeof kPngTrailer, kPngTrailer, sizeof kPngTrailer) == 0;
}

// Reads the IHDR chunk (8-byte signature, chunk length and type, width, height, depth, colour)
// and the last 12 bytes, so a truncated file is found without decoding it.
PngHeader read_png_header(const std::string& file) {
  PngHeader h;
  std::FILE* f = std::fopen(file.c_str(), "rb");
  if (f == nullptr) return h;
  unsigned char b[26];
  unsigned char tail[sizeof kPngTrailer];
  const std::size_t n = std::fread(b, 1, sizeof b, f);
  const bool tail_ok = std::fseek(f, -static_cast<long>(sizeof tail), SEEK_END) == 0 &&
                       std::fread(tail, 1, sizeof tail, f) == sizeof tail;
  std::fclose(f);
  static constexpr unsigned char kSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (n != sizeof b || std::memcmp(b, kSignature, 8) != 0 || std::memcmp(b + 12, "IHDR", 4) != 0) {
    return h;
  }
  h.width = static_cast<int>(be32(b + 16));
  h.height = static_cast<int>(be32(b + 20));
  h.colour_type = b[25];
  h.ok = h.width > 0 && h.height > 0;
  h.complete = tail_ok && has_png_trailer(tail, sizeof tail);
  return h;
}

bool is_png(const std::string& path) {
  return path.size() >= 4 && (path.ends_with(".png") || path.ends_with(".PNG"));
}

std::map<std::string, std::string> read_meta(const fs::path& file) {
  std::map<std::string, std::string> meta;
  YAML::Node root;
  try {
    root = config::read_yaml_file(file);
  } catch (const config::ConfigError& e) {
    throw std::runtime_error(e.what());  // a recording's file is input, not the user's config
  }
  if (!root || root.IsNull()) return meta;
  if (!root.IsMap()) throw std::runtime_error(file.string() + ": meta.yaml must be a map of keys");
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    if (kv.second.IsScalar()) {
      meta[key] = kv.second.Scalar();
    } else {
      YAML::Emitter e;
      e << YAML::Flow << kv.second;
      meta[key] = e.c_str();
    }
  }
  return meta;
}

}  // namespace

ReplaySource::ReplaySource(const fs::path& dir, const ReplayConfig& config)
    : dir_(dir), config_(config) {
  if (config_.speed <= 0.0 || !std::isfinite(config_.speed)) {
    throw std::invalid_argument("ReplaySource: speed must be a positive number");
  }
  if (config_.start_frame < 0 || config_.max_frames < 0) {
    throw std::invalid_argument("ReplaySource: start_frame and max_frames must be >= 0");
  }
  if (!fs::is_directory(dir_)) {
    throw std::runtime_error("recording " + dir_.string() +
                             " is not a directory; pass the folder that holds rig.yaml and "
                             "frames.csv");
  }
  const fs::path rig = dir_ / "rig.yaml";
  if (!fs::exists(rig)) {
    throw std::runtime_error("recording " + dir_.string() + " has no rig.yaml (expected " +
                             rig.string() + "); every recording needs its calibration");
  }
  calib_ = model::load_stereo_calibration(rig);
  const fs::path frames = dir_ / "frames.csv";
  if (!fs::exists(frames)) {
    throw std::runtime_error("recording " + dir_.string() + " has no frames.csv (expected " +
                             frames.string() + ")");
  }
  rows_ = read_frames_csv(frames);
  if (rows_.empty()) throw std::runtime_error(frames.string() + ": the recording has no frames");
  if (static_cast<std::size_t>(config_.start_frame) >= rows_.size()) {
    throw std::runtime_error(fmt::format("recording {}: start_frame {} is beyond its {} frames",
                                         dir_.string(), config_.start_frame, rows_.size()));
  }
  if (fs::exists(dir_ / "truth.csv")) truth_ = read_truth_csv(dir_ / "truth.csv");
  if (fs::exists(dir_ / "meta.yaml")) meta_ = read_meta(dir_ / "meta.yaml");

  left_paths_.reserve(rows_.size());
  right_paths_.reserve(rows_.size());
  for (const FrameRow& r : rows_) {
    left_paths_.push_back((dir_ / r.left).string());
    right_paths_.push_back((dir_ / r.right).string());
  }
  if (config_.check_images) {
    check_image_headers();
  } else {
    // Grey or colour decoding still follows the recording: ask the first frame's PNGs.
    const auto flags_of = [](const std::string& path) {
      const PngHeader h = read_png_header(path);
      return h.ok && (h.colour_type == 0 || h.colour_type == 4) ? cv::IMREAD_GRAYSCALE
                                                                : cv::IMREAD_COLOR;
    };
    left_flags_ = flags_of(left_paths_[static_cast<std::size_t>(config_.start_frame)]);
    right_flags_ = flags_of(right_paths_[static_cast<std::size_t>(config_.start_frame)]);
  }

  const std::size_t first = static_cast<std::size_t>(config_.start_frame);
  seq_span_ = rows_.back().seq - rows_[first].seq + 1;
  const int64_t span = rows_.back().t_left_ns - rows_[first].t_left_ns;
  const std::size_t n = rows_.size() - first;
  const int64_t period = n > 1 ? span / static_cast<int64_t>(n - 1) : kDefaultPeriodNs;
  time_span_ns_ = span + period;
  index_ = first;
  stats_.detail = "replay " + dir_.string();
  spdlog::info("replay: {} ({} frames{}{})", dir_.string(), rows_.size(),
               truth_.empty() ? "" : ", truth", config_.realtime ? ", realtime" : "");
}

void ReplaySource::check_image_headers() {
  const auto camera_size = [](const model::CameraCalibration& c) {
    return cv::Size(c.width, c.height);
  };
  const cv::Size rig_size[2] = {camera_size(calib_.left), camera_size(calib_.right)};
  bool flags_set[2] = {false, false};
  int unreadable = 0;
  for (std::size_t i = 0; i < rows_.size(); ++i) {
    cv::Size size[2];
    const std::string* paths[2] = {&left_paths_[i], &right_paths_[i]};
    bool header_ok[2] = {false, false};
    for (int c = 0; c < 2; ++c) {
      const std::string& path = *paths[c];
      std::error_code ec;
      if (!fs::is_regular_file(path, ec)) {
        throw std::runtime_error(
            fmt::format("recording {}: frame seq {} names a missing {} image {}", dir_.string(),
                        rows_[i].seq, c == 0 ? "left" : "right", path));
      }
      if (!is_png(path)) continue;
      const PngHeader h = read_png_header(path);
      if (!h.ok || !h.complete) {
        const char* what = !h.ok ? "has no valid PNG header" : "is truncated (no PNG IEND chunk)";
        if (config_.fail_on_damaged) {
          throw std::runtime_error(fmt::format(
              "recording {}: frame seq {}: {} image {} {}; re-record or remove its frames.csv row",
              dir_.string(), rows_[i].seq, c == 0 ? "left" : "right", path, what));
        }
        ++unreadable;  // decoding will fail too; the frame is then skipped and counted
        spdlog::warn("replay: {} {}; its frame (seq {}) will be skipped", path, what, rows_[i].seq);
        if (!h.ok) continue;
      }
      header_ok[c] = true;
      size[c] = cv::Size(h.width, h.height);
      if (!flags_set[c]) {
        const bool grey = h.colour_type == 0 || h.colour_type == 4;
        (c == 0 ? left_flags_ : right_flags_) = grey ? cv::IMREAD_GRAYSCALE : cv::IMREAD_COLOR;
        flags_set[c] = true;
      }
      if (rig_size[c].width > 0 && size[c] != rig_size[c]) {
        throw std::runtime_error(
            fmt::format("recording {}: {} is {}x{} but rig.yaml gives the {} camera {}x{}",
                        dir_.string(), path, size[c].width, size[c].height,
                        c == 0 ? "left" : "right", rig_size[c].width, rig_size[c].height));
      }
    }
    if (header_ok[0] && header_ok[1] && size[0] != size[1]) {
      throw std::runtime_error(fmt::format(
          "recording {}: size mismatch between cameras at seq {}: {} is {}x{} but {} is {}x{}",
          dir_.string(), rows_[i].seq, left_paths_[i], size[0].width, size[0].height,
          right_paths_[i], size[1].width, size[1].height));
    }
  }
  if (unreadable > 0) spdlog::warn("replay: {} image(s) with a damaged header", unreadable);
}

bool ReplaySource::decode(const std::string& file, int flags, cv::Mat& out) {
  std::FILE* f = std::fopen(file.c_str(), "rb");
  if (f == nullptr) return false;
  bool ok = std::fseek(f, 0, SEEK_END) == 0;
  const long size = ok ? std::ftell(f) : -1;
  ok = ok && size > 0 && std::fseek(f, 0, SEEK_SET) == 0;
  if (ok) {
    file_buffer_.resize(static_cast<std::size_t>(size));
    ok = std::fread(file_buffer_.data(), 1, file_buffer_.size(), f) == file_buffer_.size();
  }
  std::fclose(f);
  if (!ok) return false;
  // libpng decodes a truncated file into a partly grey image without an error.
  if (is_png(file) && !has_png_trailer(file_buffer_.data(), file_buffer_.size())) return false;
  const cv::Mat encoded(1, static_cast<int>(file_buffer_.size()), CV_8UC1, file_buffer_.data());
  try {
    cv::imdecode(encoded, flags, &out);
  } catch (const cv::Exception&) {
    return false;
  }
  return !out.empty();
}

bool ReplaySource::next(StereoFrame& out) {
  const std::size_t first = static_cast<std::size_t>(config_.start_frame);
  while (true) {
    {
      const std::lock_guard lock(mutex_);
      if (stop_requested_) return false;
    }
    if (config_.max_frames > 0 && stats_.frames_out >= static_cast<uint64_t>(config_.max_frames)) {
      return false;
    }
    if (index_ >= rows_.size()) {
      // A pass that yielded nothing (every image damaged) would loop forever.
      if (!config_.loop || stats_.frames_out == out_at_pass_start_) return false;
      out_at_pass_start_ = stats_.frames_out;
      index_ = first;
      ++loops_;
    }
    const std::size_t i = index_++;
    const FrameRow& row = rows_[i];
    const bool left_ok = decode(left_paths_[i], left_flags_, out.left);
    const bool right_ok = left_ok && decode(right_paths_[i], right_flags_, out.right);
    const char* problem = nullptr;
    if (!left_ok || !right_ok) {
      problem = "damaged (truncated or corrupt) image";
    } else if (out.left.size() != out.right.size()) {
      problem = "size mismatch between cameras in";
    } else if (calib_.left.width > 0 &&
               (out.left.cols != calib_.left.width || out.left.rows != calib_.left.height)) {
      problem = "size differs from rig.yaml in";
    }
    if (problem != nullptr) {
      spdlog::warn("replay: skipping frame seq {}: {} {}", row.seq, problem,
                   left_ok ? right_paths_[i] : left_paths_[i]);
      const std::lock_guard lock(mutex_);
      ++stats_.frames_damaged;
      continue;
    }
    out.seq = row.seq + loops_ * seq_span_;
    const int64_t shift = static_cast<int64_t>(loops_) * time_span_ns_;
    out.t_left_ns = row.t_left_ns + shift;
    out.t_right_ns = row.t_right_ns + shift;
    out.pan_rad = row.pan_rad;
    out.tilt_rad = row.tilt_rad;
    out.stages.clear();
    if (config_.realtime && anchored_ && out.t_left_ns - last_rec_ns_ > kMaxPacedGapNs) {
      // A recording's clock that jumps (a camera reset, a broken writer) would be waited
      // through, days for a 1e15 ns jump: say so and go on from this frame instead.
      spdlog::warn(
          "replay: the recorded clock jumps by {:.3f} s before seq {} ({}); replaying on from "
          "there instead of waiting",
          static_cast<double>(out.t_left_ns - last_rec_ns_) * 1e-9, row.seq, dir_.string());
      anchored_ = false;
    }
    last_rec_ns_ = out.t_left_ns;
    if (config_.realtime && anchored_) {
      const auto offset =
          static_cast<int64_t>(static_cast<double>(out.t_left_ns - anchor_rec_ns_) / config_.speed);
      const std::chrono::steady_clock::time_point due{
          std::chrono::nanoseconds(anchor_host_ns_ + offset)};
      std::unique_lock lock(mutex_);
      if (wake_.wait_until(lock, due, [this] { return stop_requested_; })) return false;
    }
    out.t_capture_ns = monotonic_now_ns();
    if (config_.realtime && !anchored_) {
      // The first released frame anchors the recorded clock to the host clock.
      anchored_ = true;
      anchor_host_ns_ = out.t_capture_ns;
      anchor_rec_ns_ = out.t_left_ns;
    }
    const std::lock_guard lock(mutex_);
    ++stats_.frames_out;
    return true;
  }
}

void ReplaySource::stop() {
  {
    const std::lock_guard lock(mutex_);
    stop_requested_ = true;
  }
  wake_.notify_all();
}

SourceStats ReplaySource::stats() const {
  const std::lock_guard lock(mutex_);
  return stats_;
}

}  // namespace hmc::drivers
