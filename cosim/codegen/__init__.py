"""Block equations traced into expressions and written out as Python and C (see README.md)."""
