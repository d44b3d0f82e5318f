// White balance of one camera's BGR8 image: grey-world (gains that make the mean colour grey)
// or fixed per-channel gains, with gains smoothed over time so a person walking into the
// field does not make the colours flicker.
// Thread-safety: a WhiteBalance instance is stateful (the smoothed gains) and must be used by
// one thread at a time; use one instance per camera, the two may run in parallel.
#pragma once

#include <array>
#include <opencv2/core.hpp>

#include "core/config.h"

namespace hmc::cues {

enum class WhiteBalanceMode { kOff, kGreyWorld, kFixed };
inline constexpr std::array<config::EnumName<WhiteBalanceMode>, 3> kWhiteBalanceModeNames{
    {{"off", WhiteBalanceMode::kOff},
     {"grey_world", WhiteBalanceMode::kGreyWorld},
     {"fixed", WhiteBalanceMode::kFixed}}};

struct WhiteBalanceConfig {
  /// off, grey_world or fixed.
  WhiteBalanceMode mode = WhiteBalanceMode::kGreyWorld;
  /// Fixed-mode gains in B, G, R order, unitless.
  std::array<double, 3> gains{1.0, 1.0, 1.0};
  /// Weight of the newest grey-world estimate in the exponential smoothing, 0..1 (1 = none).
  double smoothing = 0.2;
  /// Grey-world gains are clamped to [1/max_gain, max_gain], unitless.
  double max_gain = 3.0;
  /// Grey-world statistics use every `subsample`-th row and column, px.
  int subsample = 4;

  template <typename Archive>
  void serialize(Archive& a) {
    a("mode", mode, kWhiteBalanceModeNames);
    a("gains", gains, config::Range{0.05, 20.0});
    a("smoothing", smoothing, config::Range{0.001, 1.0});
    a("max_gain", max_gain, config::Range{1.0, 20.0});
    a("subsample", subsample, config::Range{1, 64});
  }
};

class WhiteBalance {
 public:
  explicit WhiteBalance(const WhiteBalanceConfig& config = {});

  /// Balances `image` (BGR8) in place. Throws std::invalid_argument for an empty or non-BGR8
  /// image. Allocates nothing.
  void process(cv::Mat& image);

  /// Current gains, B, G, R.
  const std::array<double, 3>& gains() const { return gains_; }
  /// Forget the smoothed gains (the next frame starts afresh).
  void reset();

 private:
  WhiteBalanceConfig config_;
  std::array<double, 3> gains_{1.0, 1.0, 1.0};
  bool initialised_ = false;
};

}  // namespace hmc::cues
