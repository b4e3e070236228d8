name: homogeneous
lead_speed_factor: 1.0
