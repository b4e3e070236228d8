# Beyond the paper: the extended scenario's density at 12 robots (museum.config.density_scenario:
# arena 6 sqrt(n / 12) m, n / 4 targets). Swept by experiment=extended_large.
name: extended_large
arena: 6.0
n_robots: 12
n_targets: 3
