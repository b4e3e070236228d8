# The paper's extended scenario: 6 m arena, three targets (team size swept 3, 6, 9, 12).
name: extended
arena: 6.0
n_robots: 12
n_targets: 3
