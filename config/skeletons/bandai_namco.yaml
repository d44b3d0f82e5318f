# Bandai Namco Research Motion Dataset (1 and 2) skeleton: 6 channels on every joint, rest
# orientation baked into the rotations. Local frames: x along the bone; on Head, x up, y
# forward, z to the person's left (measured on the standing first frames of the shared files).
name: bandai_namco
description: Bandai Namco Research Motion Dataset skeleton (Hips, Spine, Chest, UpperArm_L, ...)
unit_scale: 0.01
skip_leading_frames: 0
detect: [Hips, Spine, Chest, Neck, Head, UpperArm_L, LowerArm_L, Hand_L, UpperArm_R, LowerArm_R, Hand_R]
# Head centre: 9 cm above and 2 cm in front of the skull-base joint.
head: {joints: [Head], offset: [0.09, 0.02, 0.0]}
shoulder_l: {joints: [UpperArm_L]}
elbow_l: {joints: [LowerArm_L]}
wrist_l: {joints: [Hand_L]}
shoulder_r: {joints: [UpperArm_R]}
elbow_r: {joints: [LowerArm_R]}
wrist_r: {joints: [Hand_R]}
# Pelvis centre: midway between the hip joints.
torso: {joints: [UpperLeg_L, UpperLeg_R]}
waist: {joints: [Spine]}
chest: {joints: [Chest]}
neck: {joints: [Neck]}
head_base: {joints: [Head]}
head_top: {joints: [Head], offset: [0.19, 0.02, 0.0]}
nose: {joints: [Head], offset: [0.09, 0.12, 0.0]}
clavicle_l: {joints: [Shoulder_L]}
clavicle_r: {joints: [Shoulder_R]}
hand_tip_l: {joints: [Hand_L], offset: [0.17, 0.0, 0.0]}
hand_tip_r: {joints: [Hand_R], offset: [-0.17, 0.0, 0.0]}
thumb_l: {joints: [Hand_L], offset: [0.04, 0.0, 0.05]}
thumb_r: {joints: [Hand_R], offset: [-0.04, 0.0, -0.05]}
hip_l: {joints: [UpperLeg_L]}
hip_r: {joints: [UpperLeg_R]}
knee_l: {joints: [LowerLeg_L]}
knee_r: {joints: [LowerLeg_R]}
ankle_l: {joints: [Foot_L]}
ankle_r: {joints: [Foot_R]}
toe_l: {joints: [Toes_L]}
toe_r: {joints: [Toes_R]}
