"""Episode logs: MCAP is the source of truth (schemas, writer, reader); rerun is a view of it."""
