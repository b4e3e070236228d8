# The paper's simplest scenario: 4 m arena, one target, two robots.
name: simplest
arena: 4.0
n_robots: 2
n_targets: 1
