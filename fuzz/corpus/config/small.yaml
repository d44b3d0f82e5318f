run:
  processing_width: 160
  processing_height: 120
log:
  level: warn
