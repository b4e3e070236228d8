# CMOMMT's evasive targets (Parker): flee the robots sensed within evade_radius, else random walk
motion: evasive
speed: 0.1
heading_noise: 0.1
evade_radius: 1.0
evade_speed: 0.15
