"""srhc_drake/planning."""
