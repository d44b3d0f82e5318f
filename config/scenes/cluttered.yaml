# A cluttered room built from real photographs (Debian opencv-doc's example data) as wall
# pictures and furniture faces, wooden furniture, and skin-coloured distractors (an orange, a
# fruit bowl, a poster of faces) near the person's hands and head.
description: cluttered room with photos, wooden furniture and skin-like objects
void_bgr: [150, 160, 170]
floor: {pattern: wood, bgr: [70, 110, 150], accent_bgr: [40, 70, 105], period_m: 0.12}
ceiling_height_m: 2.7
ceiling: {pattern: plain, bgr: [205, 210, 212]}
light: {direction: [-0.35, -0.8, 0.45], ambient: 0.6, diffuse: 0.5}
objects:
  - {name: back wall, kind: quad, centre: [0, 1.35, 1.8], size: [10, 2.7, 0],
     surface: {pattern: stripes, bgr: [170, 185, 195], accent_bgr: [150, 168, 180], period_m: 0.25}}
  - {name: room photo, kind: quad, centre: [-1.3, 1.45, 1.78], size: [1.6, 1.2, 0],
     surface: {pattern: photo, photo: home.jpg, bgr: [255, 255, 255]}}
  - {name: building photo, kind: quad, centre: [1.25, 1.6, 1.78], size: [1.2, 0.83, 0],
     surface: {pattern: photo, photo: building.jpg, bgr: [255, 255, 255]}}
  - {name: faces poster, kind: quad, centre: [0.35, 1.95, 1.78], size: [0.8, 0.5, 0],
     surface: {pattern: photo, photo: messi5.jpg, bgr: [255, 255, 255], skin_like: true}}
  - {name: left wall, kind: quad, centre: [-2.2, 1.35, 0.0], size: [5.0, 2.7, 0], yaw_rad: -1.5708,
     surface: {pattern: photo, photo: graf1.png, bgr: [235, 235, 235]}}
  - {name: right wall, kind: quad, centre: [2.2, 1.35, 0.0], size: [5.0, 2.7, 0], yaw_rad: 1.5708,
     surface: {pattern: photo, photo: leuvenA.jpg, bgr: [235, 235, 235]}}
  - {name: wooden cupboard, kind: box, centre: [-1.1, 0.55, 1.4], size: [0.9, 1.1, 0.45],
     yaw_rad: 0.15, surface: {pattern: wood, bgr: [60, 105, 150], accent_bgr: [35, 70, 110],
     period_m: 0.05, skin_like: true}}
  - {name: shelf things, kind: quad, centre: [-1.1, 1.35, 1.35], size: [0.8, 0.5, 0],
     surface: {pattern: photo, photo: stuff.jpg, bgr: [255, 255, 255]}}
  - {name: fruit box, kind: box, centre: [-1.0, 1.25, 1.3], size: [0.3, 0.3, 0.3], yaw_rad: 0.4,
     surface: {pattern: photo, photo: fruits.jpg, bgr: [255, 255, 255], skin_like: true}}
  - {name: orange, kind: box, centre: [0.95, 1.05, 1.1], size: [0.22, 0.22, 0.22], yaw_rad: 0.7,
     surface: {pattern: photo, photo: orange.jpg, bgr: [255, 255, 255], skin_like: true}}
  - {name: side table, kind: box, centre: [1.0, 0.45, 1.1], size: [0.6, 0.9, 0.5], yaw_rad: -0.2,
     surface: {pattern: wood, bgr: [80, 125, 170], accent_bgr: [45, 85, 125], period_m: 0.04,
     skin_like: true}}
  - {name: painting, kind: quad, centre: [1.9, 1.7, 1.0], size: [0.9, 0.72, 0], yaw_rad: 1.2,
     surface: {pattern: photo, photo: starry_night.jpg, bgr: [255, 255, 255]}}
