#include "drivers/recording/recorder.h"

#include <fmt/format.h>
#include <spdlog/spdlog.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <iterator>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>

namespace hmc::drivers {
namespace {

namespace fs = std::filesystem;

void check_camera_image(const cv::Mat& image, const model::CameraCalibration& cam, const char* side,
                        uint64_t seq) {
  if (image.empty()) {
    throw std::invalid_argument(fmt::format("Recorder: frame {} has an empty {} image", seq, side));
  }
  if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3)) {
    throw std::invalid_argument(fmt::format(
        "Recorder: frame {} {} image must be 8-bit grey or BGR, got {} channels of depth {}", seq,
        side, image.channels(), image.depth()));
  }
  if (cam.width > 0 && cam.height > 0 && (image.cols != cam.width || image.rows != cam.height)) {
    throw std::invalid_argument(fmt::format(
        "Recorder: frame {} {} image is {}x{} but rig.yaml says {}x{}; record at the calibrated "
        "size or save a calibration for this size",
        seq, side, image.cols, image.rows, cam.width, cam.height));
  }
}

}  // namespace

void RecorderConfig::validate() const {
  if (image_format != "png" && image_format != "raw.zst") {
    throw config::ConfigError("image_format: '" + image_format +
                              "' is not a recording image format; use png or raw.zst");
  }
}

Recorder::Recorder(const fs::path& dir, const model::StereoCalibration& calib,
                   const RecorderConfig& config)
    : dir_(dir), calib_(calib), config_(config) {
  if (config_.png_compression < 0 || config_.png_compression > 9) {
    throw std::invalid_argument("Recorder: png_compression must be 0..9");
  }
  config_.validate();
  if (config_.image_format == "raw.zst") {
    zstd_ = std::make_unique<RawZstdEncoder>(config_.zstd_level);
    suffix_ = std::string(kRawZstdSuffix);
  } else {
    suffix_ = ".png";
  }
  std::error_code ec;
  fs::create_directories(dir_ / "left", ec);
  if (!ec) fs::create_directories(dir_ / "right", ec);
  if (ec) {
    throw std::runtime_error("Recorder: cannot create " + dir_.string() + ": " + ec.message());
  }
  if (fs::exists(dir_ / "frames.csv")) {
    throw std::runtime_error("Recorder: " + dir_.string() +
                             " already holds a recording (frames.csv); choose an empty directory "
                             "or remove the old recording first");
  }
  save_stereo_calibration(calib_, dir_ / "rig.yaml");
  frames_.open(dir_ / "frames.csv", std::ios::out | std::ios::trunc);
  if (!frames_)
    throw std::runtime_error("Recorder: cannot write " + (dir_ / "frames.csv").string());
  frames_ << kFramesCsvHeader << '\n';
  frames_.flush();
  // Run-length deflate: still lossless, about a third faster than the default strategy on
  // camera images at a similar size, which keeps live recording and hmc-synth off the CPU.
  encode_params_ = {cv::IMWRITE_PNG_COMPRESSION, config_.png_compression, cv::IMWRITE_PNG_STRATEGY,
                    cv::IMWRITE_PNG_STRATEGY_RLE};
  line_.reserve(256);
  dir_string_ = dir_.string();
  path_.reserve(dir_string_.size() + 32);
}

Recorder::~Recorder() {
  try {
    close();
  } catch (const std::exception& e) {
    spdlog::error("Recorder: closing {} failed: {}", dir_.string(), e.what());
  }
}

void Recorder::check_open(const char* what) const {
  if (closed_) {
    throw std::logic_error(std::string("Recorder: ") + what + " after close() on " + dir_.string());
  }
}

void Recorder::write_image(const cv::Mat& image, const std::string& file) {
  if (zstd_) {
    zstd_->encode(image, encoded_);
  } else if (!cv::imencode(".png", image, encoded_, encode_params_)) {
    throw std::runtime_error("Recorder: PNG encoding failed for " + file);
  }
  std::FILE* out = std::fopen(file.c_str(), "wb");
  bool ok = out != nullptr;
  if (ok) ok = std::fwrite(encoded_.data(), 1, encoded_.size(), out) == encoded_.size();
  if (out != nullptr) ok = std::fclose(out) == 0 && ok;
  if (!ok) throw std::runtime_error("Recorder: cannot write " + file + " (disk full?)");
}

void Recorder::write(const StereoFrame& frame) {
  check_open("write");
  if (last_seq_ && frame.seq <= *last_seq_) {
    throw std::invalid_argument(
        fmt::format("Recorder: seq {} does not increase (last written {})", frame.seq, *last_seq_));
  }
  check_camera_image(frame.left, calib_.left, "left", frame.seq);
  check_camera_image(frame.right, calib_.right, "right", frame.seq);
  if (frame.left.size() != frame.right.size()) {
    throw std::invalid_argument(fmt::format(
        "Recorder: frame {} left image is {}x{} but right is {}x{}; both cameras must have the "
        "same size",
        frame.seq, frame.left.cols, frame.left.rows, frame.right.cols, frame.right.rows));
  }
  if (!std::isfinite(frame.pan_rad) || !std::isfinite(frame.tilt_rad)) {
    throw std::invalid_argument(
        fmt::format("Recorder: frame {} has non-finite pan/tilt", frame.seq));
  }
  // Paths are formatted into reused strings: no allocation per frame once they have grown.
  for (const auto& [side, image] :
       {std::pair{"left", &frame.left}, std::pair{"right", &frame.right}}) {
    path_.assign(dir_string_);
    fmt::format_to(std::back_inserter(path_), "/{}/{:06d}{}", side, frame.seq, suffix_);
    write_image(*image, path_);
  }
  line_.clear();
  fmt::format_to(std::back_inserter(line_), "{},{},{},{},{},left/{:06d}{},right/{:06d}{}\n",
                 frame.seq, frame.t_left_ns, frame.t_right_ns, frame.pan_rad, frame.tilt_rad,
                 frame.seq, suffix_, frame.seq, suffix_);
  frames_ << line_;
  frames_.flush();
  if (!frames_) {
    throw std::runtime_error("Recorder: cannot write " + (dir_ / "frames.csv").string());
  }
  last_seq_ = frame.seq;
  ++frames_written_;
}

void Recorder::write_truth(uint64_t seq,
                           const std::array<Eigen::Vector3d, model::kJointCount>& joints_W) {
  check_open("write_truth");
  if (last_truth_seq_ && seq <= *last_truth_seq_) {
    throw std::invalid_argument(fmt::format(
        "Recorder: truth seq {} does not increase (last written {})", seq, *last_truth_seq_));
  }
  for (const auto& p : joints_W) {
    if (p.array().isInf().any()) {
      throw std::invalid_argument(fmt::format("Recorder: truth seq {} has an infinite joint", seq));
    }
  }
  if (!truth_.is_open()) {
    truth_.open(dir_ / "truth.csv", std::ios::out | std::ios::trunc);
    if (!truth_)
      throw std::runtime_error("Recorder: cannot write " + (dir_ / "truth.csv").string());
    truth_ << truth_csv_header() << '\n';
  }
  line_.clear();
  truth_row_.seq = seq;
  truth_row_.joints_W = joints_W;
  append_truth_row(truth_row_, line_);
  line_ += '\n';
  truth_ << line_;
  truth_.flush();
  if (!truth_) throw std::runtime_error("Recorder: cannot write " + (dir_ / "truth.csv").string());
  last_truth_seq_ = seq;
}

void Recorder::write_meta(const std::map<std::string, std::string>& meta) {
  check_open("write_meta");
  YAML::Emitter out;
  out << YAML::BeginMap;
  for (const auto& [key, value] : meta) out << YAML::Key << key << YAML::Value << value;
  out << YAML::EndMap;
  const fs::path file = dir_ / "meta.yaml";
  std::ofstream f(file, std::ios::out | std::ios::trunc);
  f << out.c_str() << '\n';
  f.close();
  if (!f) throw std::runtime_error("Recorder: cannot write " + file.string());
}

void Recorder::close() {
  if (closed_) return;
  closed_ = true;
  bool ok = true;
  if (frames_.is_open()) {
    frames_.close();
    ok = ok && !frames_.fail();
  }
  if (truth_.is_open()) {
    truth_.close();
    ok = ok && !truth_.fail();
  }
  if (!ok)
    throw std::runtime_error("Recorder: closing the CSV files in " + dir_.string() + " failed");
}

}  // namespace hmc::drivers
