// Replays a recording directory (DESIGN.md, "Recording format") as a StereoSource.
//
// Opening checks what can be checked cheaply and fails early with a message naming the file:
// missing directory, rig.yaml or frames.csv; a malformed frames.csv or truth.csv row (with its
// line number); a missing image file; PNG sizes that differ between the cameras, from frame to
// frame, or from rig.yaml; a truncated PNG (no IEND chunk) or one without a PNG header.
// An image found damaged only when it is decoded (corrupt data, CRC errors), or a visibly
// damaged one with fail_on_damaged off, is logged by path, counted in stats().frames_damaged,
// and its frame is skipped: a bad frame mid-stream is survived, not fatal.
//
// Frames carry the recorded seq, timestamps and pan/tilt; t_capture_ns is the host monotonic
// time next() released the frame. In realtime mode next() waits (condition variable, so stop()
// interrupts it) until the recorded time since the first released frame, divided by `speed`,
// has passed on the host clock; a consumer that falls behind gets the late frames at once (the
// pipeline's gate decides what to drop). A gap of more than 5 s of recorded time between two
// frames is not waited through: it is logged and the clock is anchored again at the frame after
// it. Otherwise frames come as fast as they decode.
//
// Looping (loop: true) replays the window from start_frame again; to keep seq and timestamps
// strictly increasing, pass k adds k * (seq span) to seq and k * (time span + one frame
// period) to the timestamps. truth() holds the recorded (first pass) seqs.
//
// Thread-safety: one consumer thread calls next() and stats(); stop() may be called from any
// thread. The accessors of recording contents are immutable after construction.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "core/config.h"
#include "drivers/recording/frames_csv.h"
#include "drivers/recording/truth_csv.h"
#include "drivers/stereo_source.h"
#include "model/calibration.h"

namespace hmc::drivers {

struct ReplayConfig {
  /// Pace frames by their recorded timestamps (true) or release them as fast as they decode.
  bool realtime = false;
  /// Playback speed factor in realtime mode: 2 plays twice as fast, unitless.
  double speed = 1.0;
  /// Start again from start_frame after the last frame (until max_frames or stop()).
  bool loop = false;
  /// Index (0-based row of frames.csv) of the first frame to play, frames.
  int start_frame = 0;
  /// Stop after this many frames have been returned; 0 means no limit, frames.
  int max_frames = 0;
  /// Check at open that every image file exists and that PNG headers agree in size.
  bool check_images = true;
  /// With check_images, throw at open for a PNG that is visibly damaged (truncated: no IEND
  /// chunk; no PNG header). False logs it by path and skips its frame during replay instead.
  bool fail_on_damaged = true;

  template <typename Archive>
  void serialize(Archive& a) {
    a("realtime", realtime);
    a("speed", speed, config::Range{0.01, 100.0});
    a("loop", loop);
    a("start_frame", start_frame, config::Range{0, 1e9});
    a("max_frames", max_frames, config::Range{0, 1e9});
    a("check_images", check_images);
    a("fail_on_damaged", fail_on_damaged);
  }
};

class ReplaySource : public StereoSource {
 public:
  /// Opens and checks the recording; throws std::runtime_error as described above.
  explicit ReplaySource(const std::filesystem::path& dir, const ReplayConfig& config = {});

  bool next(StereoFrame& out) override;
  void stop() override;
  SourceStats stats() const override;
  const model::StereoCalibration& calibration() const override { return calib_; }

  /// Rows in frames.csv (the whole recording, regardless of start_frame / max_frames).
  std::size_t frame_count() const { return rows_.size(); }
  bool has_truth() const { return !truth_.empty(); }
  /// truth.csv rows sorted by seq (empty without truth.csv); see find_truth().
  const std::vector<TruthRow>& truth() const { return truth_; }
  /// meta.yaml as flat key/value text (nested values as YAML text); empty without meta.yaml.
  const std::map<std::string, std::string>& meta() const { return meta_; }
  /// The frames.csv rows.
  const std::vector<FrameRow>& rows() const { return rows_; }
  const std::filesystem::path& dir() const { return dir_; }

 private:
  bool decode(const std::string& file, int flags, cv::Mat& out);
  void check_image_headers();

  std::filesystem::path dir_;
  ReplayConfig config_;
  model::StereoCalibration calib_;
  std::vector<FrameRow> rows_;
  std::vector<TruthRow> truth_;
  std::map<std::string, std::string> meta_;
  std::vector<std::string> left_paths_;  ///< full image paths, built once
  std::vector<std::string> right_paths_;
  int left_flags_ = 1;  ///< cv::IMREAD_* flags per camera, from the PNG colour type
  int right_flags_ = 1;

  // Playback position (consumer thread only).
  std::size_t index_ = 0;
  uint64_t loops_ = 0;
  uint64_t out_at_pass_start_ = 0;
  uint64_t seq_span_ = 1;
  int64_t time_span_ns_ = 0;
  bool anchored_ = false;
  int64_t anchor_host_ns_ = 0;
  int64_t anchor_rec_ns_ = 0;
  int64_t last_rec_ns_ = 0;                 ///< recorded time of the last frame released, ns
  std::vector<unsigned char> file_buffer_;  ///< reused encoded bytes
  SourceStats stats_;

  // stop() from any thread.
  mutable std::mutex mutex_;
  std::condition_variable wake_;
  bool stop_requested_ = false;
};

}  // namespace hmc::drivers
