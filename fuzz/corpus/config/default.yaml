# hmc-track's config: the settings a user is expected to edit. Every other key keeps the shipped
# default of its module's config struct: docs/config.md lists every key with its unit and range,
# and `hmc-track --print-config --config FILE` prints the effective config. Loaded strictly: an
# unknown key is an error naming the key and this file. Override any key with --set key.path=value.

run:
  mode: every-frame          # every-frame (replays: nothing drops) | realtime (latest-wins, as live)
  processing_width: 320      # px; the size the cues work at (the paper ran 320x240)
  processing_height: 240     # px
  threads: 0                 # TBB worker threads; 0 = every core

init:
  prior_distance_m: 2.5      # m from the cameras where a person is expected to stand

filter:
  filter: partitioned-qrs    # sir | qrs | partitioned | qrs-partitioned | partitioned-qrs | apf
  particles: 800             # per layer (2 layers for the partitioned filters); cost grows with it
  seed: 1                    # seed of the filter's random streams

cues:
  cues: [ed, sd, 3d]         # moving edges, 2D skin, 3D skin blobs; add c for colour histograms

log:
  level: info                # trace | debug | info | warn | error | off
