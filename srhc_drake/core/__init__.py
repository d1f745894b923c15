"""srhc_drake/core."""
