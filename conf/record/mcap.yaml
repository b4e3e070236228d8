format: mcap
