# Subject 2: average height, broad build, medium (tan) skin, long brown hair; red t-shirt with a
# white round print on the chest, short sleeves (bare forearms); beige trousers.
description: average height, broad build, medium skin, long hair, printed t-shirt
height_m: 1.72
build: 1.15
skin_bgr: [96, 134, 198]
hair_bgr: [30, 55, 95]
hair: long
shirt:
  base_bgr: [40, 40, 175]
  accent_bgr: [235, 235, 235]
  pattern: print
  stripe_period_m: 0.06
  stripe_duty: 0.4
  sleeves: short
trousers_bgr: [150, 180, 200]
shoes_bgr: [200, 200, 200]
