# The benchmark's test split (issue 25): for reporting only, never for choosing. Clip k is the
# random world of seed first_seed + k (hmc-synth --random-world SEED --split test). Its motion
# files, photographs and seeds are none of the dev split's (dev.yaml), and its people are drawn
# from other seeds; none of its motions or photographs was used to tune the tracker.
description: test split, 32 random worlds of 150 frames
first_seed: 2001
clips: 32
frames: 150
motions:
  - bn_bow_giant_001.bvh
  - bn_bye_proud_001.bvh
  - bn_byebye_childish_001.bvh
  - bn_byebye_tired_001.bvh
  - bn_guide_happy_001.bvh
  - bn_raise-up-left-hand_exhausted_001.bvh
  - bn_raise-up-left-hand_youthful_002.bvh
  - bn_raise-up-right-hand_masculine_001.bvh
  - bn_walk-turn-left_normal_001.bvh
  - bn_walk_feminine_001.bvh
  - bn_wave-both-hands_masculine_001.bvh
  - bn_wave-both-hands_youthful_001.bvh
  - bn_wave-left-hand_feminine_001.bvh
  - bn_wave-right-hand_elderly_001.bvh
  - bn_wave-right-hand_youthful_002.bvh
  - procedural:steps
  - procedural:crossing
photos: [aero3.jpg, baboon.jpg, board.jpg, box.png, box_in_scene.png, butterfly.jpg,
         chicky_512.png, ela_original.jpg, left.jpg, right.jpg, left08.jpg, left09.jpg,
         left11.jpg, left12.jpg, left13.jpg, left14.jpg, right08.jpg, right09.jpg, right11.jpg,
         right12.jpg, right13.jpg, right14.jpg, licenseplate_motion.jpg, pca_test1.jpg,
         rubberwhale1.png, rubberwhale2.png, smarties.png, squirrel_cls.jpg, sudoku.png,
         text_defocus.jpg, text_motion.jpg]
