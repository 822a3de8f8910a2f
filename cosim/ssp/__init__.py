"""SSP (System Structure and Parameterization 1.0): systems of FMUs in and out."""
