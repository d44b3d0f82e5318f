#include "sim/render/body.h"

#include <algorithm>
#include <cmath>

namespace hmc::sim {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

// A right-handed frame with `up` exact and `left` as close to the hint as possible.
Matrix3d frame_from(const Vector3d& up_hint, const Vector3d& left_hint) {
  // Coincident points (a degenerate pose) still give a valid frame.
  Vector3d up = up_hint.norm() > 1e-9 ? up_hint.normalized() : Vector3d(0, -1, 0);
  Vector3d left = left_hint - left_hint.dot(up) * up;
  if (left.norm() < 1e-9) left = up.unitOrthogonal();
  left.normalize();
  const Vector3d forward = left.cross(up);
  Matrix3d R;
  R.col(0) = left;
  R.col(1) = up;
  R.col(2) = forward;
  return R;
}

BodyPrimitive ellipsoid(BodyPart part, const Vector3d& centre, const Matrix3d& R,
                        const Vector3d& semi) {
  BodyPrimitive p;
  p.kind = BodyPrimitive::Kind::kEllipsoid;
  p.part = part;
  p.a = centre;
  p.R = R;
  p.semi = semi;
  return p;
}

BodyPrimitive capsule(BodyPart part, const Vector3d& a, const Vector3d& b, double radius) {
  BodyPrimitive p;
  p.kind = BodyPrimitive::Kind::kCapsule;
  p.part = part;
  p.a = a;
  p.b = b;
  p.semi = Vector3d::Constant(radius);
  return p;
}

// A segment's ellipsoid spanning from `from` to `to`, widths along the hint directions.
BodyPrimitive limb_ellipsoid(BodyPart part, const Vector3d& from, const Vector3d& to,
                             const Vector3d& width_hint, double half_width, double half_depth,
                             double extra_length) {
  const Vector3d axis = to - from;
  const Matrix3d R = frame_from(axis, width_hint);
  return ellipsoid(part, 0.5 * (from + to), R,
                   Vector3d(half_width, 0.5 * axis.norm() + extra_length, half_depth));
}

}  // namespace

double BodyPrimitive::bound_radius() const {
  if (kind == Kind::kEllipsoid) return semi.maxCoeff();
  return 0.5 * (b - a).norm() + semi.x();
}

void build_body(const std::array<Vector3d, kPointCount>& p, const SubjectConfig& subject,
                bool with_legs, BodyGeometry& out) {
  auto& prims = out.primitives;
  prims.clear();
  const double girth = subject.build;
  // Head and hands scale with height only, weakly; trunk and limbs also with build.
  const double size = subject.height_m / 1.75;
  const double head_size = std::sqrt(size);

  const Vector3d shoulder_mid = 0.5 * (p[kPShoulderL] + p[kPShoulderR]);
  const Vector3d torso_up = shoulder_mid - p[kPTorso];
  const Matrix3d R_torso = frame_from(torso_up, p[kPShoulderL] - p[kPShoulderR]);
  const double shoulder_half = 0.5 * (p[kPShoulderL] - p[kPShoulderR]).norm();

  out.frame.origin = p[kPTorso];
  out.frame.R = R_torso;
  out.frame.chest_height_m = 0.72 * torso_up.norm();
  out.frame.belt_height_m = 0.06 * size;

  // Pelvis: across the hips, up along the lower spine.
  const Matrix3d R_pelvis = frame_from(p[kPWaist] - p[kPTorso], p[kPHipL] - p[kPHipR]);
  prims.push_back(ellipsoid(BodyPart::kPelvis, p[kPTorso] + 0.03 * size * R_pelvis.col(1), R_pelvis,
                            Vector3d(0.165 * girth, 0.13 * size, 0.11 * girth)));
  // Abdomen: waist to chest joint, following the spine bend.
  const Matrix3d R_abdomen = frame_from(p[kPChest] - p[kPWaist], p[kPShoulderL] - p[kPShoulderR]);
  prims.push_back(
      ellipsoid(BodyPart::kAbdomen, 0.5 * (p[kPWaist] + p[kPChest]), R_abdomen,
                Vector3d(0.148 * girth, 0.5 * (p[kPChest] - p[kPWaist]).norm() + 0.07 * size,
                         0.105 * girth)));
  // Chest: from the chest joint up to just under the shoulder line.
  const Matrix3d R_chest = frame_from(shoulder_mid - p[kPChest], p[kPShoulderL] - p[kPShoulderR]);
  const double chest_half_height = 0.5 * (shoulder_mid - p[kPChest]).norm() + 0.05 * size;
  prims.push_back(ellipsoid(
      BodyPart::kChest, 0.5 * (p[kPChest] + shoulder_mid) - 0.02 * size * R_chest.col(1), R_chest,
      Vector3d(std::max(0.12, shoulder_half - 0.02) * girth, chest_half_height, 0.115 * girth)));
  // Clavicles and shoulders (deltoids).
  for (const auto& [clavicle, shoulder] :
       {std::pair{kPClavicleL, kPShoulderL}, std::pair{kPClavicleR, kPShoulderR}}) {
    prims.push_back(capsule(BodyPart::kClavicle, p[clavicle], p[shoulder], 0.05 * girth));
    prims.push_back(ellipsoid(BodyPart::kShoulder, p[shoulder] + 0.01 * R_torso.col(1), R_torso,
                              Vector3d(0.06, 0.065, 0.062) * girth));
  }
  // Arms.
  for (const auto& [shoulder, elbow, wrist, tip, thumb] :
       {std::array{kPShoulderL, kPElbowL, kPWristL, kPHandTipL, kPThumbL},
        std::array{kPShoulderR, kPElbowR, kPWristR, kPHandTipR, kPThumbR}}) {
    prims.push_back(capsule(BodyPart::kUpperArm, p[shoulder], p[elbow], 0.05 * girth));
    prims.push_back(capsule(BodyPart::kForearm, p[elbow], p[wrist], 0.04 * girth));
    // The palm runs from the wrist to two thirds of the way to the finger tip.
    const Vector3d to_tip = p[tip] - p[wrist];
    const Vector3d palm_end = p[wrist] + 0.78 * to_tip;
    BodyPrimitive hand = limb_ellipsoid(BodyPart::kHand, p[wrist], palm_end, p[thumb] - p[wrist],
                                        0.043 * head_size, 0.02 * head_size, 0.02 * head_size);
    prims.push_back(hand);
    const Vector3d thumb_base =
        p[wrist] + 0.25 * to_tip + 0.6 * (p[thumb] - p[wrist] - 0.25 * to_tip);
    prims.push_back(capsule(BodyPart::kThumb, 0.5 * (p[wrist] + thumb_base),
                            p[thumb] + 0.3 * (p[thumb] - thumb_base), 0.011 * head_size));
  }
  // Neck and head.
  prims.push_back(capsule(BodyPart::kNeck, p[kPNeck], p[kPHeadBase], 0.05 * girth));
  const Matrix3d R_head0 = frame_from(p[kPHeadTop] - p[kPHeadBase], Vector3d::Zero());
  Vector3d face = p[kPNose] - p[kPHead];
  face -= face.dot(R_head0.col(1)) * R_head0.col(1);
  if (face.norm() < 1e-9) face = R_torso.col(2);
  // left = up x forward keeps the frame right-handed.
  const Matrix3d R_head = frame_from(R_head0.col(1), R_head0.col(1).cross(face.normalized()));
  const Vector3d head_semi = Vector3d(0.077, 0.112, 0.095) * head_size;
  prims.push_back(ellipsoid(BodyPart::kHead, p[kPHead], R_head, head_semi));
  prims.push_back(ellipsoid(BodyPart::kNose,
                            p[kPHead] + R_head * Vector3d(0, -0.012, 0.088) * head_size, R_head,
                            Vector3d(0.013, 0.024, 0.02) * head_size));
  if (subject.hair == HairStyle::kLong) {
    prims.push_back(ellipsoid(BodyPart::kLongHair,
                              p[kPHead] + R_head * Vector3d(0, -0.07, -0.045) * head_size, R_head,
                              Vector3d(0.085, 0.14, 0.065) * head_size));
  }
  if (!with_legs) return;
  for (const auto& [hip, knee, ankle, toe] : {std::array{kPHipL, kPKneeL, kPAnkleL, kPToeL},
                                              std::array{kPHipR, kPKneeR, kPAnkleR, kPToeR}}) {
    prims.push_back(capsule(BodyPart::kThigh, p[hip], p[knee], 0.075 * girth));
    prims.push_back(capsule(BodyPart::kShin, p[knee], p[ankle], 0.055 * girth));
    prims.push_back(
        limb_ellipsoid(BodyPart::kFoot, p[ankle], p[toe], R_pelvis.col(0), 0.045, 0.045, 0.04));
  }
}

void transform_body(const BodyGeometry& in, const Eigen::Isometry3d& T, BodyGeometry& out) {
  out.primitives.resize(in.primitives.size());
  for (std::size_t i = 0; i < in.primitives.size(); ++i) {
    const BodyPrimitive& s = in.primitives[i];
    BodyPrimitive& d = out.primitives[i];
    d = s;
    d.a = T * s.a;
    d.b = T * s.b;
    d.R = T.linear() * s.R;
  }
  out.frame = in.frame;
  out.frame.origin = T * in.frame.origin;
  out.frame.R = T.linear() * in.frame.R;
}

}  // namespace hmc::sim
