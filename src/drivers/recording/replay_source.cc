#include "drivers/recording/replay_source.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <limits>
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
  positions_ = config_.loop ? std::numeric_limits<uint64_t>::max() : n;
  position_ = 0;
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
      PngHeader h;
      if (is_raw_zstd_path(path)) {
        // A truncated raw.zst shows only when decoded (its checksum): skipped and counted then.
        const RawZstdHeader z = read_raw_zstd_header(path);
        h.ok = z.ok;
        h.complete = true;
        h.width = z.width;
        h.height = z.height;
        h.colour_type = z.channels == 1 ? 0 : 2;
      } else if (is_png(path)) {
        h = read_png_header(path);
      }
      // A name of neither recording format (a frames.csv row naming some other file) leaves
      // h.ok false: refused here, or skipped by decode().
      const bool known_format = is_raw_zstd_path(path) || is_png(path);
      if (!h.ok || !h.complete) {
        const char* what = !known_format ? "is neither a PNG (.png) nor a raw.zst image, the "
                                           "formats of a recording"
                           : !h.ok       ? (is_raw_zstd_path(path) ? "has no valid raw.zst header"
                                                                   : "has no valid PNG header")
                                         : "is truncated (no PNG IEND chunk)";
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

ReplaySource::~ReplaySource() { stop_decoders(); }

bool ReplaySource::decode(const std::string& file, int flags, DecodeScratch& scratch,
                          cv::Mat& out) {
  std::vector<unsigned char>& buffer = scratch.bytes;
  std::FILE* f = std::fopen(file.c_str(), "rb");
  if (f == nullptr) return false;
  bool ok = std::fseek(f, 0, SEEK_END) == 0;
  const long size = ok ? std::ftell(f) : -1;
  ok = ok && size > 0 && std::fseek(f, 0, SEEK_SET) == 0;
  if (ok) {
    buffer.resize(static_cast<std::size_t>(size));
    ok = std::fread(buffer.data(), 1, buffer.size(), f) == buffer.size();
  }
  std::fclose(f);
  if (!ok) return false;
  if (is_raw_zstd_path(file)) return scratch.zstd.decode(buffer.data(), buffer.size(), out);
  // Only the recording formats: libpng decodes a truncated file into a partly grey image
  // without an error.
  if (!is_png(file) || !has_png_trailer(buffer.data(), buffer.size())) return false;
  const cv::Mat encoded(1, static_cast<int>(buffer.size()), CV_8UC1, buffer.data());
  try {
    cv::imdecode(encoded, flags, &out);
  } catch (const cv::Exception&) {
    return false;
  }
  return !out.empty();
}

ReplaySource::FrameProblem ReplaySource::decode_frame(std::size_t i, DecodeScratch& buffer,
                                                      cv::Mat& left, cv::Mat& right) const {
  if (!decode(left_paths_[i], left_flags_, buffer, left)) return FrameProblem::kLeftDamaged;
  if (!decode(right_paths_[i], right_flags_, buffer, right)) return FrameProblem::kRightDamaged;
  if (left.size() != right.size()) return FrameProblem::kCameraSizes;
  if (calib_.left.width > 0 &&
      (left.cols != calib_.left.width || left.rows != calib_.left.height)) {
    return FrameProblem::kRigSize;
  }
  return FrameProblem::kNone;
}

std::size_t ReplaySource::row_at(uint64_t position) const {
  const std::size_t first = static_cast<std::size_t>(config_.start_frame);
  return first + static_cast<std::size_t>(position % (rows_.size() - first));
}

void ReplaySource::start_decoders(uint64_t first_position) {
  ring_.resize(static_cast<std::size_t>(config_.decode_ahead));
  next_to_decode_ = first_position;
  taken_ = first_position;
  for (int t = 0; t < config_.decode_threads; ++t)
    decoders_.emplace_back([this] { decode_loop(); });
}

void ReplaySource::stop_decoders() {
  {
    const std::lock_guard lock(mutex_);
    decoders_stop_ = true;
  }
  slot_free_.notify_all();
  for (std::thread& t : decoders_) t.join();
  decoders_.clear();
}

void ReplaySource::decode_loop() {
  DecodeScratch buffer;
  const uint64_t ring = ring_.size();
  std::unique_lock lock(mutex_);
  while (true) {
    // A position's slot is free once the position one ring earlier has been handed out.
    slot_free_.wait(lock, [&] {
      return decoders_stop_ || (next_to_decode_ < positions_ && next_to_decode_ < taken_ + ring);
    });
    if (decoders_stop_) return;
    const uint64_t position = next_to_decode_++;
    DecodedFrame& slot = ring_[position % ring];
    lock.unlock();
    FrameProblem problem = FrameProblem::kError;
    try {
      problem = decode_frame(row_at(position), buffer, slot.left, slot.right);
    } catch (const std::exception& e) {
      spdlog::error("replay: decoding frame {} of {}: {}", row_at(position), dir_.string(),
                    e.what());
    }
    lock.lock();
    slot.position = position;
    slot.problem = problem;
    slot.ready = true;
    wake_.notify_all();
  }
}

bool ReplaySource::take_decoded(uint64_t position, StereoFrame& out, FrameProblem& problem) {
  std::unique_lock lock(mutex_);
  DecodedFrame& slot = ring_[position % ring_.size()];
  wake_.wait(lock, [&] { return stop_requested_ || (slot.ready && slot.position == position); });
  if (stop_requested_) return false;
  // The slot keeps `out`'s old buffers for a later frame: no allocation once sizes settle.
  std::swap(out.left, slot.left);
  std::swap(out.right, slot.right);
  problem = slot.problem;
  slot.ready = false;
  ++taken_;
  lock.unlock();
  slot_free_.notify_all();
  return true;
}

bool ReplaySource::next(StereoFrame& out) {
  const uint64_t pass_length = rows_.size() - static_cast<std::size_t>(config_.start_frame);
  while (true) {
    {
      const std::lock_guard lock(mutex_);
      if (stop_requested_) return false;
    }
    if (config_.max_frames > 0 && stats_.frames_out >= static_cast<uint64_t>(config_.max_frames)) {
      return false;
    }
    if (position_ >= positions_) return false;
    if (position_ / pass_length != loops_) {
      // A pass that yielded nothing (every image damaged) would loop forever.
      if (stats_.frames_out == out_at_pass_start_) return false;
      out_at_pass_start_ = stats_.frames_out;
      loops_ = position_ / pass_length;
    }
    const uint64_t position = position_++;
    const std::size_t i = row_at(position);
    const FrameRow& row = rows_[i];
    FrameProblem problem = FrameProblem::kNone;
    if (config_.decode_threads > 0) {
      if (decoders_.empty()) start_decoders(position);
      if (!take_decoded(position, out, problem)) return false;
    } else {
      problem = decode_frame(i, scratch_, out.left, out.right);
    }
    if (problem != FrameProblem::kNone) {
      const char* what = problem == FrameProblem::kCameraSizes ? "size mismatch between cameras in"
                         : problem == FrameProblem::kRigSize   ? "size differs from rig.yaml in"
                         : problem == FrameProblem::kError     ? "decoding failed for"
                                                           : "damaged (truncated or corrupt) image";
      spdlog::warn("replay: skipping frame seq {}: {} {}", row.seq, what,
                   problem == FrameProblem::kLeftDamaged || problem == FrameProblem::kError
                       ? left_paths_[i]
                       : right_paths_[i]);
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
