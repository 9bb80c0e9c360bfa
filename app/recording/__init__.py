"""Recording: every run on disk while it runs, crash-safe; export to the run format."""
