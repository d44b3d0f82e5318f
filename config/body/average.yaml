# The tracker's body model: an average adult (sexes pooled), metres and radians.
# The tracker uses one fixed shape for everybody, as the paper does; the synthetic subjects
# (config/subjects/) differ from it on purpose.
#
# Sources:
# - Segment lengths as fractions of stature H from D. A. Winter, "Biomechanics and Motor
#   Control of Human Movement", 4th ed., Wiley 2009, Table 4.1 / Fig. 4.1 (upper arm 0.186 H,
#   forearm 0.146 H, hand 0.108 H, shoulder (acromion) height 0.818 H, hip height ~0.530 H),
#   with H = 1.70 m (pooled adult stature, ANSUR II 2012: men 1.756 m, women 1.629 m).
# - Breadths from ANSUR II (Gordon et al., 2014, NATICK/TR-15/007): biacromial breadth
#   ~0.39 m men / 0.36 m women (glenohumeral centres sit ~2 cm inside each acromion), hip
#   breadth ~0.34 m, chest depth ~0.25 m, head breadth 0.155 m, head length 0.195 m,
#   head height (chin to vertex) ~0.23 m, hand breadth ~0.085 m.
shape:
  pelvis_to_shoulder: 0.47      # (0.818 - 0.530) H minus ~3 cm from acromion to GH centre
  pelvis_to_neck: 0.52          # C7 sits ~5 cm above the GH line
  shoulder_half_width: 0.18     # GH centres ~0.36 m apart
  neck_to_head_centre: 0.16     # C7 to the middle of the head
  # The face's skin spans chin to hairline (~0.19 of the 0.23 m head height) and the neck's
  # front joins it below the chin; the crown is hair. Their centroid sits ~4 cm under the head
  # centre (hmc-oracle finds the synthetic people's head blobs 5-8 cm under it).
  face_skin_down: 0.04
  face_skin_forward: 0.0        # see body_model.h: ties the head to the poorly seen yaw
  head_half_width: 0.078
  head_half_height: 0.115
  head_half_depth: 0.095
  torso_bottom_half_width: 0.16
  torso_top_half_width: 0.15
  torso_depth_ratio: 0.68       # chest depth / chest breadth
  upper_arm_length: 0.30        # 0.186 H = 0.316 m; GH to elbow axis slightly less
  forearm_length: 0.25          # 0.146 H
  hand_length: 0.18             # 0.108 H
  palm_centre_fraction: 0.25    # hand skin centroid from the wrist: relaxed, fingers curled
  shoulder_radius: 0.050
  elbow_radius: 0.040
  wrist_radius: 0.030
  fingertip_radius: 0.022
limits:
  # torso x, y, z (m); yaw, pitch, roll; shoulder L flex, abd, rot; shoulder R flex, abd, rot;
  # elbow L, elbow R (rad). Ranges of motion after the AAOS "Joint Motion: Method of Measuring
  # and Recording" tables (shoulder flexion 180, extension 50, abduction 170, rotation
  # 70/90 degrees; elbow 0-150 degrees). The torso pitches forward up to 1.5 rad (bending over
  # to pick something up, hips and spine together) but leans back only 0.6 rad.
  min: [-3.0, -2.5, 0.3, -1.6, -0.6, -0.5, -0.9, -0.3, -1.2, -0.9, -0.3, -1.2, 0.0, 0.0]
  max: [3.0, 2.5, 6.0, 1.6, 1.5, 0.5, 3.1, 2.9, 1.6, 3.1, 2.9, 1.6, 2.6, 2.6]
