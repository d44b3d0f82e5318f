# CMU Graphics Lab motions in the Reallusion iClone / Character Creator skeleton (CC_Base_*).
# Local frames: y along the bone; on CC_Base_Head, y up, z forward, x to the person's left
# (from the eye joints of the shared files). The files start with a T-pose frame.
name: cmu_iclone
description: CMU mocap converted to the iClone CC_Base_* skeleton
unit_scale: 0.01
skip_leading_frames: 1
detect: [CC_Base_Hip, CC_Base_Head, CC_Base_L_Upperarm, CC_Base_L_Forearm, CC_Base_L_Hand, CC_Base_R_Upperarm, CC_Base_R_Forearm, CC_Base_R_Hand]
# Head centre: 9 cm above and 2 cm in front of the skull-base joint (the eyes sit 8 cm above
# and 8 cm in front of it).
head: {joints: [CC_Base_Head], offset: [0.0, 0.09, 0.02]}
shoulder_l: {joints: [CC_Base_L_Upperarm]}
elbow_l: {joints: [CC_Base_L_Forearm]}
wrist_l: {joints: [CC_Base_L_Hand]}
shoulder_r: {joints: [CC_Base_R_Upperarm]}
elbow_r: {joints: [CC_Base_R_Forearm]}
wrist_r: {joints: [CC_Base_R_Hand]}
torso: {joints: [CC_Base_L_Thigh, CC_Base_R_Thigh]}
waist: {joints: [CC_Base_Spine01]}
chest: {joints: [CC_Base_Spine02]}
neck: {joints: [CC_Base_NeckTwist01]}
head_base: {joints: [CC_Base_Head]}
head_top: {joints: [CC_Base_Head], offset: [0.0, 0.19, 0.02]}
nose: {joints: [CC_Base_Head], offset: [0.0, 0.09, 0.12]}
clavicle_l: {joints: [CC_Base_L_Clavicle]}
clavicle_r: {joints: [CC_Base_R_Clavicle]}
hand_tip_l: {joints: [CC_Base_L_Mid3]}
hand_tip_r: {joints: [CC_Base_R_Mid3]}
thumb_l: {joints: [CC_Base_L_Thumb2]}
thumb_r: {joints: [CC_Base_R_Thumb2]}
hip_l: {joints: [CC_Base_L_Thigh]}
hip_r: {joints: [CC_Base_R_Thigh]}
knee_l: {joints: [CC_Base_L_Calf]}
knee_r: {joints: [CC_Base_R_Calf]}
ankle_l: {joints: [CC_Base_L_Foot]}
ankle_r: {joints: [CC_Base_R_Foot]}
toe_l: {joints: [CC_Base_L_ToeBase]}
toe_r: {joints: [CC_Base_R_ToeBase]}
