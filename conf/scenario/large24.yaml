# Beyond the paper: the extended scenario's density at 24 robots (museum.config.density_scenario:
# arena 6 sqrt(n / 12) m, n / 4 targets). Swept by experiment=extended_large.
name: extended_large
arena: 8.485281374238571
n_robots: 24
n_targets: 6
