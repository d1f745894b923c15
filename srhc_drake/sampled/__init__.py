"""srhc_drake/sampled."""
