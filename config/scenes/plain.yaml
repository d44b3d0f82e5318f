# A plain room: an off-white wall 1.6 m behind the person, a grey floor. The easy case.
description: plain wall behind the person
void_bgr: [200, 205, 210]
floor: {pattern: plain, bgr: [120, 125, 130]}
ceiling_height_m: 2.8
ceiling: {pattern: plain, bgr: [215, 218, 220]}
light: {direction: [0.3, -0.8, 0.5], ambient: 0.6, diffuse: 0.5}
objects:
  - {name: back wall, kind: quad, centre: [0, 1.4, 1.6], size: [10, 2.8, 0],
     surface: {pattern: plain, bgr: [190, 198, 205]}}
