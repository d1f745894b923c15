"""srhc_drake/robots."""
