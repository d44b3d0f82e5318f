# The benchmark's dev split (issue 25): for looking and choosing. Clip k is the random world of
# seed first_seed + k (hmc-synth --random-world SEED --split dev), drawn from the motions and
# photographs below only. The test split (test.yaml) shares none of them, nor any seed: choose
# on this split, report on that one. The standard set's four motions and every photograph the
# hand-made scenes use are here, since the tracker has been tuned on them.
description: dev split, 32 random worlds of 150 frames
first_seed: 1001
clips: 32
frames: 150
motions:
  - bn_wave-both-hands_normal_001.bvh
  - cmu_002_06.bvh
  - bn_raise-up-both-hands_normal_001.bvh
  - bn_guide_normal_001.bvh
  - bn_bye_normal_001.bvh
  - cmu_002_10.bvh
  - bn_wave-right-hand_normal_001.bvh
  - bn_byebye_happy_001.bvh
  - bn_bow_old_001.bvh
  - bn_bye_sad_001.bvh
  - bn_guide_old_001.bvh
  - bn_walk-back_normal_001.bvh
  - bn_raise-up-right-hand_feminine_002.bvh
  - bn_wave-both-hands_active_003.bvh
  - bn_wave-left-hand_exhausted_002.bvh
  - bn_raise-up-both-hands_elderly_005.bvh
  - procedural:wave
  - procedural:reach
  - procedural:exercise
photos: [apple.jpg, blox.jpg, building.jpg, fruits.jpg, graf1.png, home.jpg, leuvenA.jpg,
         messi5.jpg, orange.jpg, starry_night.jpg, stuff.jpg, graf3.png, leuvenB.jpg, aloeL.jpg,
         aloeR.jpg, basketball1.png, basketball2.png, HappyFish.jpg, aero1.jpg,
         left01.jpg, left02.jpg, left03.jpg, left04.jpg, left05.jpg, left06.jpg, left07.jpg,
         right01.jpg, right02.jpg, right03.jpg, right04.jpg, right05.jpg, right06.jpg,
         right07.jpg]
