# hmc_pf: see ../../../shared/DESIGN.md
