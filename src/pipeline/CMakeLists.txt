# hmc_pipeline: see ../../../shared/DESIGN.md
