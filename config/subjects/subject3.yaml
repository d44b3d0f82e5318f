# Subject 3: short, slight build, dark skin, short black hair; green and grey checked shirt, long
# sleeves; black trousers.
description: shorter adult, slight build, dark skin, checked long-sleeved shirt
height_m: 1.62
build: 0.85
skin_bgr: [55, 78, 120]
hair_bgr: [15, 15, 20]
hair: short
shirt:
  base_bgr: [60, 120, 40]
  accent_bgr: [170, 170, 170]
  pattern: checks
  stripe_period_m: 0.05
  stripe_duty: 0.45
  sleeves: long
trousers_bgr: [35, 30, 30]
shoes_bgr: [40, 60, 90]
