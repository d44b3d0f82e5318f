// The cues module's one config struct (key `cues` of the tracker config), and the cue set.
// Cue names, as in config and on the command line (`--cues ed,sd,3d`): ed (moving edges),
// sd (2D skin distance), 3d (3D skin blobs), c (colour histograms).
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

#include "core/config.h"
#include "cues/blobs3d/blobs3d_cue.h"
#include "cues/colour/colour_cue.h"
#include "cues/edges/edge_cue.h"
#include "cues/person/silhouette.h"
#include "cues/preprocess/preprocessor.h"
#include "cues/skin/skin_cue.h"

namespace hmc::cues {

enum class Cue : int { kEdges = 0, kSkin = 1, kBlobs3D = 2, kColour = 3 };
inline constexpr int kCueCount = 4;
inline constexpr std::array<std::string_view, kCueCount> kCueNames{"ed", "sd", "3d", "c"};

/// Which cues the likelihood combines.
struct CueSet {
  std::array<bool, kCueCount> on{};
  bool has(Cue c) const { return on[static_cast<int>(c)]; }
  void set(Cue c, bool value = true) { on[static_cast<int>(c)] = value; }
  /// "ed,sd,3d" form.
  std::string to_string() const;
};

/// Parses a comma-separated list such as "ed,sd,3d" (spaces allowed). Throws
/// std::invalid_argument naming the bad entry and the allowed names, for an unknown or repeated
/// name or an empty list.
CueSet parse_cue_set(std::string_view text);
CueSet cue_set_from_names(const std::vector<std::string>& names);

/// The prior the rig's floor (model::FloorPlane, rig.yaml `floor`) puts on the pelvis. A person
/// who stands, bends, squats or sits on a chair keeps the hip centres at least this high; the
/// likelihood alone cannot tell a person bent over at the hips from one sunk to the floor (the
/// face is hidden and the hands leave the image in both). No effect on a rig without a floor.
struct FloorPriorConfig {
  /// Lowest pelvis (hip centre) height above the floor that costs nothing, m; 0 turns it off.
  double min_pelvis_height_m = 0.3;
  /// Below it, log l falls as a Gaussian of this sd in the shortfall, m.
  double sigma_m = 0.05;

  template <typename Archive>
  void serialize(Archive& a) {
    a("min_pelvis_height_m", min_pelvis_height_m, config::Range{0.0, 2.0});
    a("sigma_m", sigma_m, config::Range{0.001, 10.0});
  }
};

struct CuesConfig {
  /// Cues combined in the likelihood, any of: ed, sd, 3d, c.
  std::vector<std::string> cues{"ed", "sd", "3d"};
  /// Undistortion, rectification, resizing and white balance of both images, before any cue.
  PreprocessConfig preprocess;
  /// Cue ed: the model's contours against the moving edges of the left image.
  EdgeConfig ed;
  /// Cue sd: the model's head and hands against the skin blobs of the left image.
  SkinConfig sd;
  /// Cue 3d: the model's head and hands against the skin blobs triangulated from both images,
  /// with the face detector and the body depth from block matching.
  Blobs3DConfig blobs3d;
  /// Cue c: colour histograms of the torso and arms against a reference learnt when locked.
  ColourConfig c;
  /// Per-person adaptation of the skin model shared by sd and 3d (skin_adaptation.h).
  SkinAdaptationConfig skin_adapt;
  FloorPriorConfig floor;
  /// The body against the person region's silhouette (cues/person/silhouette.h).
  SilhouetteConfig silhouette;

  template <typename Archive>
  void serialize(Archive& a) {
    a("cues", cues);
    a("preprocess", preprocess);
    a("ed", ed);
    a("sd", sd);
    a("3d", blobs3d);
    a("c", c);
    a("skin_adapt", skin_adapt);
    a("floor", floor);
    a("silhouette", silhouette);
  }
  /// Throws config::ConfigError for an unknown or repeated cue name.
  void validate() const;
  CueSet cue_set() const { return cue_set_from_names(cues); }
};

/// The skin model file named by `sd.skin_model`: absolute as given, otherwise relative to
/// `config_dir` (the tracker's config/ directory).
std::filesystem::path skin_model_path(const CuesConfig& config,
                                      const std::filesystem::path& config_dir);

/// For a config file in a directory of its own (/etc/hmc/tracker.yaml): a relative
/// `sd.skin_model` that is not beside the config file (`config_dir`) but is in the shared data
/// (`data_dir`, /usr/share/hmc/config when installed) becomes that file's absolute path, so the
/// effective config names the file loaded. Otherwise `config` is left as it is.
void resolve_skin_model(CuesConfig& config, const std::filesystem::path& config_dir,
                        const std::filesystem::path& data_dir);

}  // namespace hmc::cues
