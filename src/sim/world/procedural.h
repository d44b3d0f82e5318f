// Built-in procedural motions, so hmc-synth and the demo work without any data files.
//
// Each motion is a Bvh in memory on the `hmc_*` skeleton that config/skeletons/procedural.yaml
// maps (y up, facing +z, the person's left along +x, centimetres, zero angles = standing with
// the arms hanging), so it goes through Motion exactly like a file. The motions are smooth
// sums of sinusoids: deterministic, no random state. Thread-safety: pure functions.
#pragma once

#include <string>
#include <vector>

#include "sim/world/bvh.h"

namespace hmc::sim {

/// The names make_procedural_motion accepts: "wave" (right arm waving overhead), "reach"
/// (alternate forward reaches), "exercise" (both arms raised sideways and forwards), "steps"
/// (small side steps and turns of the whole body, arms swinging), "crossing" (walks sideways
/// +-1 m across the room and back every 8 s, a fixed camera's view too narrow to keep it).
std::vector<std::string> procedural_motion_names();

/// A procedural motion `duration_s` long sampled at `fps` (the BVH frame rate; Motion
/// resamples it to any output rate). Throws std::invalid_argument for an unknown name (listing
/// the known ones) or a non-positive duration or rate.
Bvh make_procedural_motion(const std::string& name, double duration_s = 20.0, double fps = 60.0);

}  // namespace hmc::sim
