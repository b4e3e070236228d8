motion: random_walk
speed: 0.1
heading_noise: 0.1
