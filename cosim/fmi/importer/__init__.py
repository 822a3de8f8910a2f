"""fmi.importer."""
