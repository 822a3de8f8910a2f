"""What a run produces: results, metrics, plots, progress, and writing a run's files."""
