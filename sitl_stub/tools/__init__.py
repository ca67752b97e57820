"""Developer tools for the stub (not imported by it)."""
