# The skeleton of hmc-synth's built-in procedural motions (sim/world/procedural.h): y up,
# facing +z, the person's left along +x, identity rest orientation, centimetres, arms hanging
# along -y. A 1.76 m person: toes and ankles 4-5 cm above the sole.
name: procedural
description: hmc built-in procedural motions (hmc_* joints)
unit_scale: 0.01
skip_leading_frames: 0
detect: [hmc_pelvis, hmc_head, hmc_upperarm_l, hmc_upperarm_r]
head: {joints: [hmc_head], offset: [0.0, 0.09, 0.02]}
shoulder_l: {joints: [hmc_upperarm_l]}
elbow_l: {joints: [hmc_forearm_l]}
wrist_l: {joints: [hmc_hand_l]}
shoulder_r: {joints: [hmc_upperarm_r]}
elbow_r: {joints: [hmc_forearm_r]}
wrist_r: {joints: [hmc_hand_r]}
torso: {joints: [hmc_thigh_l, hmc_thigh_r]}
waist: {joints: [hmc_spine]}
chest: {joints: [hmc_chest]}
neck: {joints: [hmc_neck]}
head_base: {joints: [hmc_head]}
head_top: {joints: [hmc_head], offset: [0.0, 0.19, 0.02]}
nose: {joints: [hmc_head], offset: [0.0, 0.09, 0.12]}
clavicle_l: {joints: [hmc_clavicle_l]}
clavicle_r: {joints: [hmc_clavicle_r]}
hand_tip_l: {joints: [hmc_hand_l], offset: [0.0, -0.17, 0.0]}
hand_tip_r: {joints: [hmc_hand_r], offset: [0.0, -0.17, 0.0]}
thumb_l: {joints: [hmc_hand_l], offset: [0.0, -0.04, 0.05]}
thumb_r: {joints: [hmc_hand_r], offset: [0.0, -0.04, 0.05]}
hip_l: {joints: [hmc_thigh_l]}
hip_r: {joints: [hmc_thigh_r]}
knee_l: {joints: [hmc_shin_l]}
knee_r: {joints: [hmc_shin_r]}
ankle_l: {joints: [hmc_foot_l]}
ankle_r: {joints: [hmc_foot_r]}
toe_l: {joints: [hmc_foot_l], offset: [0.0, -0.01, 0.13]}
toe_r: {joints: [hmc_foot_r], offset: [0.0, -0.01, 0.13]}
