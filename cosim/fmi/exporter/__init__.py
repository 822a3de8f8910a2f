"""fmi.exporter."""
