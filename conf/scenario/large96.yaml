# Beyond the paper: the extended scenario's density at 96 robots (museum.config.density_scenario:
# arena 6 sqrt(n / 12) m, n / 4 targets). Swept by experiment=extended_large.
name: extended_large
arena: 16.970562748477143
n_robots: 96
n_targets: 24
