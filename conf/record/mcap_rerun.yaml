format: mcap_rerun
