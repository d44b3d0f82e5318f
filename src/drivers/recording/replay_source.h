// Replays a recording directory (docs/architecture.md, "Recording format") as a StereoSource.
// Images are PNG or raw.zst (drivers/recording/raw_zstd.h), told apart by their file names.
//
// Opening checks what can be checked cheaply and fails early with a message naming the file:
// missing directory, rig.yaml or frames.csv; a malformed frames.csv or truth.csv row (with its
// line number); a missing image file; PNG sizes that differ between the cameras, from frame to
// frame, or from rig.yaml; a truncated PNG (no IEND chunk) or one without a PNG header; a file
// named as neither a PNG (.png) nor a raw.zst image.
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
// Decoding ahead (decode_threads > 0): from the first next() on, that many threads decode the
// coming frames, in play order, into a ring of decode_ahead preallocated frames, and next()
// hands them out in the same order (swapping buffers with `out`, so no frame is allocated once
// the ring is sized). The frames, their order and the counters are the same as decoding in
// next(); a consumer that reads as fast as one thread decodes gets them up to
// decode_threads times as fast.
//
// Thread-safety: one consumer thread calls next() and stats(); stop() may be called from any
// thread. The accessors of recording contents are immutable after construction. The decode
// threads are internal.
#pragma once

#include <condition_variable>
#include <cstdint>
#include <filesystem>
#include <map>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "core/config.h"
#include "drivers/recording/frames_csv.h"
#include "drivers/recording/raw_zstd.h"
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
  /// Threads that decode frames ahead of next(), count; 0 decodes in next(), on its caller.
  int decode_threads = 2;
  /// Frames decoded ahead of next() with decode_threads > 0 (the ring's size), frames.
  int decode_ahead = 4;

  template <typename Archive>
  void serialize(Archive& a) {
    a("realtime", realtime);
    a("speed", speed, config::Range{0.01, 100.0});
    a("loop", loop);
    a("start_frame", start_frame, config::Range{0, 1e9});
    a("max_frames", max_frames, config::Range{0, 1e9});
    a("check_images", check_images);
    a("fail_on_damaged", fail_on_damaged);
    a("decode_threads", decode_threads, config::Range{0, 16});
    a("decode_ahead", decode_ahead, config::Range{1, 64});
  }
};

class ReplaySource : public StereoSource {
 public:
  /// Opens and checks the recording; throws std::runtime_error as described above.
  explicit ReplaySource(const std::filesystem::path& dir, const ReplayConfig& config = {});
  ~ReplaySource() override;
  ReplaySource(const ReplaySource&) = delete;
  ReplaySource& operator=(const ReplaySource&) = delete;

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
  /// Why a frame is skipped.
  enum class FrameProblem { kNone, kLeftDamaged, kRightDamaged, kCameraSizes, kRigSize, kError };
  /// One frame decoded ahead: both images and what was wrong with them, if anything.
  struct DecodedFrame {
    cv::Mat left;
    cv::Mat right;
    uint64_t position = 0;  ///< place in the play order
    FrameProblem problem = FrameProblem::kNone;
    bool ready = false;  ///< decoded and not yet handed out
  };

  /// What a decoding thread reuses from one image to the next.
  struct DecodeScratch {
    std::vector<unsigned char> bytes;  ///< the encoded file
    RawZstdDecoder zstd;
  };
  /// Reads and decodes one image file (PNG with cv::IMREAD_* `flags`, or raw.zst) into `out`.
  static bool decode(const std::string& file, int flags, DecodeScratch& scratch, cv::Mat& out);
  /// Decodes row `i` into `left`/`right`; says why the frame is unusable, if it is.
  FrameProblem decode_frame(std::size_t i, DecodeScratch& scratch, cv::Mat& left,
                            cv::Mat& right) const;
  void check_image_headers();
  /// Row of frames.csv at play position `position` (passes over [start_frame, end) in a loop).
  std::size_t row_at(uint64_t position) const;
  void decode_loop();
  /// Takes the frame at play position `position` from the ring into `out` (waits for it);
  /// false when stopped.
  bool take_decoded(uint64_t position, StereoFrame& out, FrameProblem& problem);
  /// Starts the decode threads at play position `first_position` (the first next()).
  void start_decoders(uint64_t first_position);
  void stop_decoders();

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
  uint64_t loops_ = 0;
  uint64_t out_at_pass_start_ = 0;
  uint64_t seq_span_ = 1;
  int64_t time_span_ns_ = 0;
  bool anchored_ = false;
  int64_t anchor_host_ns_ = 0;
  int64_t anchor_rec_ns_ = 0;
  int64_t last_rec_ns_ = 0;  ///< recorded time of the last frame released, ns
  uint64_t position_ = 0;    ///< play position of the next frame to release
  DecodeScratch scratch_;    ///< decode_threads 0: next()'s own
  SourceStats stats_;

  // stop() from any thread; the ring between the decode threads and next().
  mutable std::mutex mutex_;
  std::condition_variable wake_;       ///< stop(), a decoded frame ready
  std::condition_variable slot_free_;  ///< a ring slot handed out, or the decoders stop
  bool stop_requested_ = false;
  bool decoders_stop_ = false;
  uint64_t next_to_decode_ = 0;  ///< play position the next free decoder takes
  uint64_t taken_ = 0;           ///< play positions handed out of the ring
  uint64_t positions_ = 0;       ///< play positions there are (UINT64_MAX looping)
  std::vector<DecodedFrame> ring_;
  std::vector<std::thread> decoders_;
};

}  // namespace hmc::drivers
