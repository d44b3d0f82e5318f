# The Bumblebee-class stereo head of bumblebee-like.yaml (640x480, 12 cm baseline, ~60 degree
# horizontal field, model::default_stereo_calibration()) on a FLIR PTU-D46.
# The `ptu:` section holds the mount calibration (T_W_base: the PTU base in the robot frame W;
# T_tilt_C: the left camera on the tilt stage; camera-like axes, see model/calibration.h) and,
# for live use, the driver settings (any key of drivers/ptu/ptu_config.h). Keys not listed
# there are errors. Add `source:` per camera and `sync:` to use it with hmc-track --live.
# `floor:` (optional) is the floor in W, a point on it and its upward normal: the tracker then
# keeps the person's pelvis at least cues.floor.min_pelvis_height_m above it.
left:
  width: 640
  height: 480
  K: [554.256258422, 0, 319.5, 0, 554.256258422, 239.5, 0, 0, 1]
  D: [-0.12, 0.05, 0, 0, 0]
right:
  width: 640
  height: 480
  K: [554.256258422, 0, 321, 0, 554.256258422, 238.8, 0, 0, 1]
  D: [-0.11, 0.045, 0, 0, 0]
R: [0.999992000011, -7.99997333337e-06, 0.00399998133337, 0, 0.999998000001, 0.00199999866667, -0.00399998933334, -0.0019999826667, 0.999990000027]
T: [-0.12, 0.0005, 0.001]
ptu:
  port: /dev/ttyUSB0        # or a stable /dev/serial/by-id/... link
  baud: 9600                # the PTU-D46 factory setting
  reply_timeout_ms: 250
  poll_period_ms: 20        # position measurements for pan_tilt_at(), ms
  T_W_base:                 # PTU base = W, here the robot frame at the pan axis
    R: [1, 0, 0, 0, 1, 0, 0, 0, 1]
    T: [0, 0, 0]
  T_tilt_C:                 # left camera 6 cm left of and 5 cm above the tilt axis, 2 cm ahead
    R: [1, 0, 0, 0, 1, 0, 0, 0, 1]
    T: [-0.06, -0.05, 0.02]
floor:                      # measure it on the robot: here 1.3 m below the pan axis, level
  point: [0, 1.3, 0]
  up: [0, -1, 0]
