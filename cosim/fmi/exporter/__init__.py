"""Exporting blocks as native C FMUs (FMI 2.0 / 3.0, CS and ME)."""
