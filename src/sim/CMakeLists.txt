# hmc_sim: see ../../../shared/DESIGN.md
