# hmc_model: see ../../../shared/DESIGN.md
