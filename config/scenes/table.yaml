# The person stands close behind a counter-height table (top 1.02 m) that hides the lower torso
# and legs from a camera at 1.3 m, 2.5 m away; objects on it (a box of blocks, an apple).
description: a table in front of the person, occluding the lower torso
void_bgr: [170, 175, 180]
floor: {pattern: checks, bgr: [110, 115, 120], accent_bgr: [90, 95, 100], period_m: 0.4}
ceiling_height_m: 2.7
ceiling: {pattern: plain, bgr: [210, 212, 215]}
light: {direction: [0.25, -0.85, 0.45], ambient: 0.6, diffuse: 0.5}
objects:
  - {name: back wall, kind: quad, centre: [0, 1.35, 1.7], size: [10, 2.7, 0],
     surface: {pattern: plain, bgr: [175, 190, 200]}}
  - {name: picture, kind: quad, centre: [-1.2, 1.6, 1.68], size: [1.0, 0.8, 0],
     surface: {pattern: photo, photo: starry_night.jpg, bgr: [255, 255, 255]}}
  - {name: table top, kind: box, centre: [0, 1.0, -0.4], size: [1.6, 0.04, 0.4],
     surface: {pattern: wood, bgr: [70, 115, 160], accent_bgr: [40, 75, 115], period_m: 0.06,
     skin_like: true}}
  - {name: table front, kind: quad, centre: [0, 0.49, -0.6], size: [1.6, 0.98, 0],
     surface: {pattern: wood, bgr: [60, 100, 140], accent_bgr: [35, 65, 100], period_m: 0.08,
     skin_like: true}}
  - {name: blocks, kind: box, centre: [0.5, 1.09, -0.45], size: [0.18, 0.14, 0.18], yaw_rad: 0.5,
     surface: {pattern: photo, photo: blox.jpg, bgr: [255, 255, 255]}}
  - {name: apple, kind: box, centre: [-0.5, 1.07, -0.45], size: [0.1, 0.1, 0.1], yaw_rad: 0.3,
     surface: {pattern: photo, photo: apple.jpg, bgr: [255, 255, 255], skin_like: true}}
