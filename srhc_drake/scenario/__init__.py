"""srhc_drake/scenario."""
