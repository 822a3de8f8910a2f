"""Loading diagrams: YAML with line numbers, --set overrides, the block library registry."""
