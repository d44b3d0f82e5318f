# hmc_drivers: see ../../../shared/DESIGN.md
