// Random worlds (issue 25): one seed draws a whole synthetic world — the person (stature,
// segment lengths, skin tone, hair, clothes), the room (walls, furniture, occluders, a
// bystander), the light and the camera — from distributions meant to cover what a robot meets
// in homes, labs and public places, so that a tracker cannot be tuned to one small world.
//
// What a world may be drawn from is a WorldPool: the motions and wall photographs of one
// benchmark split (config/benchmark/*.yaml), so the dev and test splits never share a motion
// file, a photograph or a seed. The draw is deterministic: the same seed and pool give the same
// WorldConfig on any machine (a local splitmix64 stream, no std:: distributions, whose output
// differs between standard libraries), and the renderer then gives the same images.
//
// Sources of the distributions, cited where they are used in random_world.cc: stature and
// limb proportions (Winter, "Biomechanics and Motor Control of Human Movement", after Drillis
// and Contini; the ANSUR II 2012 survey's spreads and sex differences), skin colour (CIELAB
// skin measurements and their ITA classes, Chardon et al. 1991, Del Bino et al. 2006/2013,
// which track Fitzpatrick phototypes I-VI), colour temperatures of real lamps (2700 K
// incandescent to 6500 K overcast daylight).
// Thread-safety: plain functions on caller data; reentrant.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "core/config.h"
#include "sim/synth/synthetic_world.h"

namespace hmc::sim {

/// What a random world may use: one benchmark split's share of the motions and photographs.
struct WorldPool {
  /// Motions: BVH file names (under motions_dir) and "procedural:NAME" entries.
  std::vector<std::string> motions;
  /// Wall photographs: file names under photo_dir (Debian opencv-doc's example data).
  std::vector<std::string> photos;
  /// Where the BVH files are, path.
  std::filesystem::path motions_dir;
  /// Where the photographs are, path.
  std::filesystem::path photo_dir = "/usr/share/doc/opencv-doc/examples/data";
  /// Where the skeleton maps are (config/skeletons), path; used to measure a file's skeleton.
  std::filesystem::path skeletons_dir;
};

/// One benchmark split as the repository defines it (config/benchmark/NAME.yaml).
struct BenchmarkSplitConfig {
  /// Free text for reports.
  std::string description;
  /// Clip k (0-based) is the world of seed first_seed + k.
  uint64_t first_seed = 1;
  /// Clips in the split.
  int clips = 32;
  /// Frames per clip (at 30 fps).
  int frames = 150;
  /// BVH file names under $HMC_DATA_DIR/motions and "procedural:NAME" entries.
  std::vector<std::string> motions;
  /// Photographs under the opencv-doc example data.
  std::vector<std::string> photos;

  template <typename Archive>
  void serialize(Archive& a) {
    a("description", description);
    a("first_seed", first_seed);
    a("clips", clips, config::Range{1, 100000});
    a("frames", frames, config::Range{1, 100000});
    a("motions", motions);
    a("photos", photos);
  }
  void validate() const;
};

/// The split file of `name` ("dev", "test") under `config_dir`/benchmark/, or `name` itself
/// when it names a YAML file.
std::filesystem::path benchmark_split_file(const std::filesystem::path& config_dir,
                                           const std::string& name);
/// Loads a split strictly; throws config::ConfigError naming the file (and the splits there
/// are, for an unknown name).
BenchmarkSplitConfig load_benchmark_split(const std::filesystem::path& config_dir,
                                          const std::string& name);

/// The pool of a split: its motions and photos, with where they live.
WorldPool make_pool(const BenchmarkSplitConfig& split, const std::filesystem::path& motions_dir,
                    const std::filesystem::path& config_dir);

/// Every photograph of the opencv-doc example data the sampler may use: the real photographs
/// among the files that Debian's opencv-doc ships (no logos, renders, drawings or text
/// charts). The splits divide this list between them.
const std::vector<std::string>& real_photographs();

/// Draws worlds from one pool. Measures each of the pool's motions once on construction (its
/// skeleton's proportions, its length, whether it walks), so sample() opens no file.
/// Thread-safety: immutable after construction; sample() is const and reentrant.
class RandomWorldSampler {
 public:
  /// Throws std::invalid_argument for an empty pool and std::runtime_error naming a motion
  /// file that cannot be read.
  explicit RandomWorldSampler(WorldPool pool);
  ~RandomWorldSampler();
  RandomWorldSampler(RandomWorldSampler&&) noexcept;

  /// The world of `seed`. The result validates.
  WorldConfig sample(uint64_t seed) const;
  const WorldPool& pool() const { return pool_; }

  struct MotionFacts;

 private:
  WorldPool pool_;
  std::vector<MotionFacts> facts_;  ///< per pool_.motions entry
};

/// One world, for a single draw: RandomWorldSampler(pool).sample(seed).
WorldConfig sample_random_world(uint64_t seed, const WorldPool& pool);

/// The Fitzpatrick phototype (1..6) of a skin colour, from its individual typology angle
/// ITA = atan((L* - 50) / b*) in degrees (Del Bino et al.'s bands: > 55 I, 41..55 II,
/// 28..41 III, 10..28 IV, -30..10 V, < -30 VI). `lab` is CIELAB (D65).
int phototype_from_lab(const std::array<double, 3>& lab);
/// CIELAB (D65) of an 8-bit BGR sRGB colour, and back (clamped to 0..255).
std::array<double, 3> bgr_to_lab(const std::array<double, 3>& bgr);
std::array<double, 3> lab_to_bgr(const std::array<double, 3>& lab);

}  // namespace hmc::sim
