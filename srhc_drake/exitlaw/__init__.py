"""srhc_drake/exitlaw."""
