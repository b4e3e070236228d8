# Robot 0 is 30% faster than the others.
name: heterogeneous
lead_speed_factor: 1.3
