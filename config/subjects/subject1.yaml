# Subject 1: tall, slim, light skin, short dark hair; navy shirt with white horizontal stripes,
# long sleeves; jeans.
description: tall slim adult, light skin, striped long-sleeved shirt
height_m: 1.86
build: 0.92
skin_bgr: [150, 172, 224]
hair_bgr: [25, 35, 55]
hair: short
shirt:
  base_bgr: [110, 50, 20]
  accent_bgr: [225, 225, 225]
  pattern: stripes
  stripe_period_m: 0.07
  stripe_duty: 0.35
  sleeves: long
trousers_bgr: [120, 80, 50]
shoes_bgr: [30, 30, 30]
