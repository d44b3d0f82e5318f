# hmc_cues: see ../../../shared/DESIGN.md
