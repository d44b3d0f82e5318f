// Writes the recording format (docs/architecture.md): rig.yaml, frames.csv, left/ and right/
// images, optional truth.csv and meta.yaml. Image files are named by seq: left/000042.png, or
// left/000042.raw.zst in the faster format of raw_zstd.h (image_format: raw.zst).
//
// Every frames.csv and truth.csv row is flushed as it is written, so a recording cut short by a
// crash replays up to its last complete frame. Encoding reuses one buffer (no per-frame
// allocation once the first frame is written, beyond what OpenCV's PNG encoder does inside).
// Thread-compatible: one thread writes.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/stereo_frame.h"
#include "drivers/recording/frames_csv.h"
#include "drivers/recording/raw_zstd.h"
#include "drivers/recording/truth_csv.h"
#include "model/body_model.h"
#include "model/calibration.h"

namespace hmc::drivers {

struct RecorderConfig {
  /// Image file format, both lossless: png, or raw.zst (zstd-compressed pixels, several times
  /// faster to decode; see drivers/recording/raw_zstd.h).
  std::string image_format = "png";
  /// PNG zlib compression level, 0 (fastest, largest) to 9 (slowest, smallest); lossless.
  int png_compression = 1;
  /// raw.zst zstd level, 1 (fastest) to 19 (smallest).
  int zstd_level = 1;

  template <typename Archive>
  void serialize(Archive& a) {
    a("image_format", image_format);
    a("png_compression", png_compression, config::Range{0, 9});
    a("zstd_level", zstd_level, config::Range{1, 19});
  }
  /// Throws config::ConfigError naming image_format when it is neither png nor raw.zst.
  void validate() const;
};

class Recorder {
 public:
  /// Creates `dir` (and parents) and writes rig.yaml. Throws std::runtime_error if `dir`
  /// already holds a recording (frames.csv) — pick an empty directory — or cannot be written.
  Recorder(const std::filesystem::path& dir, const model::StereoCalibration& calib,
           const RecorderConfig& config = {});
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  /// Writes both images (in image_format) and one frames.csv row. Images must be 8-bit, 1 or 3
  /// channels, of the same size, and of the size rig.yaml gives each camera; seq must increase.
  /// Throws std::invalid_argument for a frame breaking these rules (nothing is written for it) and
  /// std::runtime_error when the disk write fails.
  void write(const StereoFrame& frame);

  /// Appends a truth.csv row (created with its header on first use). Joints in W, metres, in
  /// model::kJointNames order. seq must increase.
  void write_truth(uint64_t seq, const std::array<Eigen::Vector3d, model::kJointCount>& joints_W);

  /// Writes (or rewrites) meta.yaml with these key/value pairs.
  void write_meta(const std::map<std::string, std::string>& meta);

  /// Flushes and closes the files. Idempotent; further writes throw. The destructor calls it
  /// and logs (never throws) if closing fails.
  void close();

  const std::filesystem::path& dir() const { return dir_; }
  /// Number of frames written so far.
  uint64_t frames_written() const { return frames_written_; }

 private:
  void write_image(const cv::Mat& image, const std::string& file);
  void check_open(const char* what) const;

  std::filesystem::path dir_;
  model::StereoCalibration calib_;
  RecorderConfig config_;
  std::ofstream frames_;
  std::ofstream truth_;
  bool closed_ = false;
  uint64_t frames_written_ = 0;
  std::optional<uint64_t> last_seq_;
  std::optional<uint64_t> last_truth_seq_;
  std::vector<unsigned char> encoded_;  ///< reused encoded image
  std::vector<int> encode_params_;
  std::unique_ptr<RawZstdEncoder> zstd_;  ///< set for image_format raw.zst
  std::string suffix_;                    ///< ".png" or ".raw.zst"
  std::string line_;                      ///< reused CSV line
  std::string dir_string_;                ///< dir_ as text
  std::string path_;                      ///< reused image path
  TruthRow truth_row_;
};

}  // namespace hmc::drivers
