"""analysis/checks."""
