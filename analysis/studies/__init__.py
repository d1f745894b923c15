"""analysis/studies."""
