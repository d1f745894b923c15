"""srhc_drake/viz."""
