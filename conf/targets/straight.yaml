# constant velocity, reflecting off the walls
motion: straight
speed: 0.1
