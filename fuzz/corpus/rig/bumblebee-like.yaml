# A Bumblebee-class stereo head: 640x480, 12 cm baseline, ~60 degree horizontal field, mild
# barrel distortion. This is model::default_stereo_calibration(); the synthetic world renders
# with it. Calibrate a real head with hmc-calib.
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
