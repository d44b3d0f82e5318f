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

BodyPrimitive box(BodyPart part, const Vector3d& centre, const Matrix3d& R, const Vector3d& half) {
  BodyPrimitive p;
  p.kind = BodyPrimitive::Kind::kBox;
  p.part = part;
  p.a = centre;
  p.R = R;
  p.semi = half;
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

// Spectacle frames on a head at `centre` with axes R (left, up, forward), for the head
// ellipsoid of build_body at size `s`: an oval rim of thin capsules about a centimetre in
// front of each eye (the eyes the renderer paints at unit-sphere (+-0.36, 0.14, 0.92)), a
// bridge between the rims and temple arms back to the ears.
void add_glasses(const Vector3d& centre, const Matrix3d& R, double s,
                 std::vector<BodyPrimitive>& prims) {
  auto at = [&](double x, double y, double z) -> Vector3d {
    return centre + R * (Vector3d(x, y, z) * s);
  };
  constexpr double kRadius = 0.0025, kRimX = 0.021, kRimY = 0.015, kEyeX = 0.028, kEyeY = 0.016;
  constexpr double kZ = 0.097;
  constexpr int kSegments = 10;
  for (const double side : {1.0, -1.0}) {
    for (int k = 0; k < kSegments; ++k) {
      const double a0 = 2.0 * M_PI * k / kSegments, a1 = 2.0 * M_PI * (k + 1) / kSegments;
      prims.push_back(
          capsule(BodyPart::kGlasses,
                  at(side * (kEyeX + kRimX * std::cos(a0)), kEyeY + kRimY * std::sin(a0), kZ),
                  at(side * (kEyeX + kRimX * std::cos(a1)), kEyeY + kRimY * std::sin(a1), kZ),
                  kRadius * s));
    }
    prims.push_back(capsule(BodyPart::kGlasses, at(side * (kEyeX + kRimX), kEyeY, kZ - 0.002),
                            at(side * 0.081, kEyeY + 0.002, -0.01), kRadius * s));
  }
  prims.push_back(capsule(BodyPart::kGlasses, at(kEyeX - kRimX, kEyeY + 0.004, kZ + 0.002),
                          at(kRimX - kEyeX, kEyeY + 0.004, kZ + 0.002), kRadius * s));
}

}  // namespace

double BodyPrimitive::bound_radius() const {
  if (kind == Kind::kEllipsoid) return semi.maxCoeff();
  if (kind == Kind::kBox) return semi.norm();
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
  // Head, face and hair also follow head_scale (children); hands keep head_size.
  const double face_size = head_size * subject.head_scale;

  const Vector3d shoulder_mid = 0.5 * (p[kPShoulderL] + p[kPShoulderR]);
  const Vector3d torso_up = shoulder_mid - p[kPTorso];
  const Matrix3d R_torso = frame_from(torso_up, p[kPShoulderL] - p[kPShoulderR]);
  const double shoulder_half = 0.5 * (p[kPShoulderL] - p[kPShoulderR]).norm();

  out.frame.origin = p[kPTorso];
  out.frame.R = R_torso;
  out.frame.chest_height_m = 0.72 * torso_up.norm();
  out.frame.belt_height_m = 0.06 * size;
  const double chest_half_width = std::max(0.12, shoulder_half - 0.02) * girth;
  out.frame.chest_half_width_m = chest_half_width;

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
  prims.push_back(ellipsoid(BodyPart::kChest,
                            0.5 * (p[kPChest] + shoulder_mid) - 0.02 * size * R_chest.col(1),
                            R_chest, Vector3d(chest_half_width, chest_half_height, 0.115 * girth)));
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
    const HeldHand this_hand = wrist == kPWristL ? HeldHand::kLeft : HeldHand::kRight;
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
    const HeldObjectConfig& held = subject.held_object;
    if (held.hand == this_hand) {
      // Gripped at the fingers: centred at the palm's far end, its second extent along the
      // forearm, its first towards the thumb.
      const Matrix3d R_held = frame_from(p[wrist] - p[elbow], p[thumb] - p[wrist]);
      prims.push_back(box(BodyPart::kHeldObject, palm_end, R_held,
                          0.5 * Vector3d(held.size[0], held.size[1], held.size[2])));
    }
  }
  // Neck and head.
  prims.push_back(capsule(BodyPart::kNeck, p[kPNeck], p[kPHeadBase], 0.05 * girth));
  const Matrix3d R_head0 = frame_from(p[kPHeadTop] - p[kPHeadBase], Vector3d::Zero());
  Vector3d face = p[kPNose] - p[kPHead];
  face -= face.dot(R_head0.col(1)) * R_head0.col(1);
  if (face.norm() < 1e-9) face = R_torso.col(2);
  // left = up x forward keeps the frame right-handed.
  const Matrix3d R_head = frame_from(R_head0.col(1), R_head0.col(1).cross(face.normalized()));
  const Vector3d head_semi = Vector3d(0.077, 0.112, 0.095) * face_size;
  prims.push_back(ellipsoid(BodyPart::kHead, p[kPHead], R_head, head_semi));
  prims.push_back(ellipsoid(BodyPart::kNose,
                            p[kPHead] + R_head * Vector3d(0, -0.012, 0.088) * face_size, R_head,
                            Vector3d(0.013, 0.024, 0.02) * face_size));
  if (subject.hair == HairStyle::kLong) {
    prims.push_back(ellipsoid(BodyPart::kLongHair,
                              p[kPHead] + R_head * Vector3d(0, -0.07, -0.045) * face_size, R_head,
                              Vector3d(0.085, 0.14, 0.065) * face_size));
  }
  if (subject.glasses) add_glasses(p[kPHead], R_head, face_size, prims);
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
