"""srhc_drake/systems."""
