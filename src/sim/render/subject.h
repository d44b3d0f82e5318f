// A rendered person's look: body size, head size, skin tone, hair, clothing, glasses and a
// held object. One YAML file per subject in config/subjects/ (subject1.yaml ...). Colours are
// 8-bit BGR as OpenCV stores them; sizes in metres. Thread-safety: plain values.
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "core/config.h"

namespace hmc::sim {

enum class ClothPattern { kPlain, kStripes, kChecks, kPrint };
inline constexpr std::array<config::EnumName<ClothPattern>, 4> kClothPatternNames{
    {{"plain", ClothPattern::kPlain},
     {"stripes", ClothPattern::kStripes},
     {"checks", ClothPattern::kChecks},
     {"print", ClothPattern::kPrint}}};

enum class SleeveLength { kShort, kLong };
inline constexpr std::array<config::EnumName<SleeveLength>, 2> kSleeveLengthNames{
    {{"short", SleeveLength::kShort}, {"long", SleeveLength::kLong}}};

enum class HairStyle { kShort, kLong, kBald };
inline constexpr std::array<config::EnumName<HairStyle>, 3> kHairStyleNames{
    {{"short", HairStyle::kShort}, {"long", HairStyle::kLong}, {"bald", HairStyle::kBald}}};

enum class HeldHand { kNone, kLeft, kRight };
inline constexpr std::array<config::EnumName<HeldHand>, 3> kHeldHandNames{
    {{"none", HeldHand::kNone}, {"left", HeldHand::kLeft}, {"right", HeldHand::kRight}}};

struct ShirtConfig {
  /// Main cloth colour, BGR 0..255.
  std::array<double, 3> base_bgr{160.0, 90.0, 40.0};
  /// Second colour of stripes, checks or print, BGR 0..255.
  std::array<double, 3> accent_bgr{230.0, 230.0, 230.0};
  ClothPattern pattern = ClothPattern::kStripes;
  /// Period of stripes and checks, m.
  double stripe_period_m = 0.06;
  /// Fraction of a period drawn in the accent colour, unitless.
  double stripe_duty = 0.4;
  SleeveLength sleeves = SleeveLength::kLong;

  template <typename Archive>
  void serialize(Archive& a) {
    a("base_bgr", base_bgr, config::Range{0.0, 255.0});
    a("accent_bgr", accent_bgr, config::Range{0.0, 255.0});
    a("pattern", pattern, kClothPatternNames);
    a("stripe_period_m", stripe_period_m, config::Range{0.01, 0.5});
    a("stripe_duty", stripe_duty, config::Range{0.05, 0.95});
    a("sleeves", sleeves, kSleeveLengthNames);
  }
};

/// A box held in one hand (a phone, a bottle, a book): centred just beyond the palm, its
/// second extent along the forearm; drawn as scene (it is not the person).
struct HeldObjectConfig {
  /// The hand holding it; none draws nothing.
  HeldHand hand = HeldHand::kNone;
  /// Box extents: across the hand (thumb side), along the forearm, through the palm, m.
  std::array<double, 3> size{0.08, 0.2, 0.08};
  /// Colour, BGR 0..255.
  std::array<double, 3> bgr{40.0, 140.0, 200.0};

  template <typename Archive>
  void serialize(Archive& a) {
    a("hand", hand, kHeldHandNames);
    a("size", size, config::Range{0.01, 0.6});
    a("bgr", bgr, config::Range{0.0, 255.0});
  }
};

struct SubjectConfig {
  /// Free text shown in meta.yaml.
  std::string description;
  /// Standing height the motion's skeleton is scaled to (0.9 for a child), m.
  double height_m = 1.75;
  /// Girth of torso, limbs and head relative to an average adult, unitless.
  double build = 1.0;
  /// Skin colour of face, neck, hands and bare arms, BGR 0..255.
  std::array<double, 3> skin_bgr{150.0, 172.0, 224.0};
  /// Hair colour, BGR 0..255.
  std::array<double, 3> hair_bgr{30.0, 40.0, 60.0};
  HairStyle hair = HairStyle::kShort;
  ShirtConfig shirt;
  /// Trousers colour, BGR 0..255.
  std::array<double, 3> trousers_bgr{60.0, 50.0, 45.0};
  /// Shoe colour, BGR 0..255.
  std::array<double, 3> shoes_bgr{25.0, 25.0, 25.0};
  /// Head (with face, nose and hair) size relative to an adult's head at this height;
  /// children's heads are relatively larger, unitless.
  double head_scale = 1.0;
  /// Spectacle frames: rims around both eyes, a bridge and temple arms.
  bool glasses = false;
  /// Spectacle frame colour, BGR 0..255.
  std::array<double, 3> glasses_bgr{20.0, 20.0, 20.0};
  /// An open jacket over the shirt: shoulders, torso sides and back, and sleeves to the wrist;
  /// the shirt shows in a strip down the front a third of the chest wide.
  bool jacket = false;
  /// Jacket colour, BGR 0..255.
  std::array<double, 3> jacket_bgr{70.0, 60.0, 50.0};
  HeldObjectConfig held_object;

  template <typename Archive>
  void serialize(Archive& a) {
    a("description", description);
    a("height_m", height_m, config::Range{0.9, 2.2});
    a("build", build, config::Range{0.7, 1.5});
    a("skin_bgr", skin_bgr, config::Range{0.0, 255.0});
    a("hair_bgr", hair_bgr, config::Range{0.0, 255.0});
    a("hair", hair, kHairStyleNames);
    a("shirt", shirt);
    a("trousers_bgr", trousers_bgr, config::Range{0.0, 255.0});
    a("shoes_bgr", shoes_bgr, config::Range{0.0, 255.0});
    a("head_scale", head_scale, config::Range{0.7, 1.5});
    a("glasses", glasses);
    a("glasses_bgr", glasses_bgr, config::Range{0.0, 255.0});
    a("jacket", jacket);
    a("jacket_bgr", jacket_bgr, config::Range{0.0, 255.0});
    a("held_object", held_object);
  }
};

/// The file of subject `id` (1, 2, 3, ...) under `config_dir`/subjects/.
std::filesystem::path subject_file(const std::filesystem::path& config_dir, int id);

/// Loads subject `id` strictly. Throws config::ConfigError listing the subjects there are when
/// the file does not exist.
SubjectConfig load_subject(const std::filesystem::path& config_dir, int id,
                           const std::vector<std::string>& sets = {});

}  // namespace hmc::sim
