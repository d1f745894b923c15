"""srhc_drake/engine."""
