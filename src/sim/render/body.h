// The rendered person: smooth primitives (ellipsoids and capsules, deliberately not the
// tracker's truncated cones) hung on the skeleton map's points, so every BVH joint the map
// covers moves something: pelvis, spine, chest, clavicles, neck, head with hair and nose,
// upper arms, forearms, hands with thumbs, legs and feet; spectacle frames and a held box
// when the subject has them. Units: metres; frame: whatever frame the points are in (W for
// build, a camera frame after transform). Thread-safety: plain values.
#pragma once

#include <Eigen/Geometry>
#include <cstdint>
#include <vector>

#include "sim/render/subject.h"
#include "sim/world/skeleton_map.h"

namespace hmc::sim {

/// What a pixel of the label image shows.
enum class SurfaceLabel : uint8_t {
  kNone = 0,        ///< nothing (void)
  kScene = 1,       ///< walls, floor, furniture
  kSkinLikeObject,  ///< a skin-coloured or wooden distractor in the scene
  kSkin,            ///< face, neck, hands, bare arms
  kHair,
  kFaceFeature,  ///< eyes, brows, lips
  kCloth,
  kShoes,
};

enum class BodyPart : uint8_t {
  kPelvis,
  kAbdomen,
  kChest,
  kClavicle,
  kShoulder,
  kUpperArm,
  kForearm,
  kHand,
  kThumb,
  kNeck,
  kHead,
  kNose,
  kLongHair,
  kThigh,
  kShin,
  kFoot,
  kGlasses,     ///< spectacle frames (SubjectConfig::glasses)
  kHeldObject,  ///< a box in one hand (SubjectConfig::held_object); not the person
};

/// One primitive. Ellipsoid: centre `a`, axes = columns of `R` (person's left, up, forward),
/// semi-axes `semi`. Capsule: segment a -> b, radius semi.x(). Box: centre `a`, axes = columns
/// of `R`, half extents `semi`.
struct BodyPrimitive {
  enum class Kind : uint8_t { kEllipsoid, kCapsule, kBox };
  Kind kind = Kind::kEllipsoid;
  BodyPart part = BodyPart::kPelvis;
  Eigen::Vector3d a = Eigen::Vector3d::Zero();
  Eigen::Vector3d b = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  Eigen::Vector3d semi = Eigen::Vector3d::Constant(0.05);
  /// Radius of a sphere around the primitive (culling and screen bounds), m.
  double bound_radius() const;
  Eigen::Vector3d bound_centre() const { return kind == Kind::kCapsule ? 0.5 * (a + b) : a; }
};

/// The torso's axes, for clothing textures: origin at the pelvis centre, columns of R are the
/// person's left, up, forward.
struct BodyFrame {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  double chest_height_m = 0.35;      ///< chest print centre above the origin along up, m
  double belt_height_m = 0.05;       ///< shirt above, trousers below, m
  double chest_half_width_m = 0.15;  ///< half the chest's width along left, m
};

struct BodyGeometry {
  std::vector<BodyPrimitive> primitives;
  BodyFrame frame;
};

/// Builds the person's primitives from the map's points (W, m). `with_legs` false leaves out
/// thighs, shins and feet. Reuses `out`'s storage.
void build_body(const std::array<Eigen::Vector3d, kPointCount>& points,
                const SubjectConfig& subject, bool with_legs, BodyGeometry& out);

/// Moves a body into another frame: out = T * in (T_B_A applied to geometry in A).
void transform_body(const BodyGeometry& in, const Eigen::Isometry3d& T, BodyGeometry& out);

}  // namespace hmc::sim
