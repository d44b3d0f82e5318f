# hmc-track defaults. Loaded strictly: an unknown key is an error naming the key and this file.
# Anything not written here keeps the in-class default of its module's config struct (the
# whole effective config is dumped to the log at start-up). Override with --set key.path=value.

run:
  mode: every-frame          # every-frame (replay default) | realtime (latest-wins gate)
  processing_width: 320      # px; the paper ran at 320x240
  processing_height: 240     # px
  threads: 0                 # TBB workers; 0 = every core
  max_in_flight: 2           # frames inside the graph at once (pipelining depth)
  status_period_s: 1.0

init:
  prior_distance_m: 2.5
  use_detections: true       # propose from the triangulated head blob while searching/lost

filter:
  filter: partitioned-qrs    # the paper's Table I
  # Per layer (2 layers for the partitioned filters). The paper ran 400; twice that costs
  # ~4 ms a frame here (every-frame 66 -> 64 fps on object manipulation, realtime p99 28 ->
  # 29 ms) and finds the likelihood's best mode more often: standard set 10.02 -> 9.53 cm,
  # the other recordings 16.85 -> 15.65, the demo 6.92 -> 6.56.
  particles: 800
  seed: 1
  # Random walk per frame in State order (m, rad): torso x y z, yaw pitch roll, then the arms.
  # The torso turns and leans far slower than the arms swing (~1.5 rad/s at most), and a
  # still torso makes no moving edges, so a 0.2 rad/frame walk on its lean let the pelvis
  # swing 30 cm sideways under a well-placed head (plain wave: torso RMS 34 cm -> 11 cm).
  sigma: [0.05, 0.05, 0.05, 0.1, 0.05, 0.05, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2, 0.2]
  # A weak prior towards an upright torso (0.5 rad ~ 29 deg): without one the lean drifted
  # (pitch mean 0.24 rad on the table scene) and swung the pelvis 10-20 cm in depth. It was
  # 0.2 rad while the pitch stopped at 0.6 rad; people bending over to 1.4 rad need a weaker
  # one, and 0.8 rad let the torso fall over on people raising their arms.
  upright_prior_sd_rad: 0.5
  # People bend forward to pick things up, and rarely lean back or sideways: a forward pitch
  # has its own, weaker sd. Symmetric at 0.8 rad, upright torsos settled 25 deg sideways (arm
  # waving 9.8 -> 10.6 cm); forward only, object manipulation's bend 17.5 -> 15.9 cm.
  upright_prior_forward_sd_rad: 0.8
  # While tracking, this share of the particles tries an arm reaching a detected skin blob
  # (init.hand_proposals).
  tracking_proposal_share: 0.2

cues:
  cues: [ed, sd, 3d]         # moving edges, 2D skin, 3D skin blobs (add c for colour)
  3d:
    # The head blob is labelled by metric area (the cue's documented fallback) rather than by
    # the Haar face cascade: the cascade costs ~170 ms a frame at 320x240 on the 2-core target,
    # far over the 33 ms budget, and fires on hands and textured shirts, which mislabels the
    # head. Turn it on for close-range use where faces are large and speed matters less.
    use_face_detector: false
  skin_adapt:
    # Learn the person's skin chroma from the tracked face and narrow the generic skin locus to
    # it while tracking (cues/skin/skin_adaptation.h): in the cluttered room the locus also
    # takes wood, beige walls and shirt stripes, and the hands and head parked on them.
    # Standard set, 6 seeds: joint RMS 29.4 -> 21.4 cm (object manipulation 47.4 -> 30.5).
    enabled: true

projector:
  # No cue reads the right camera's contour (3D blobs score in W), so skip it: about 40% of the
  # per-particle cost; the right view of ModelView is then left empty.
  project_right: false

log:
  level: info
