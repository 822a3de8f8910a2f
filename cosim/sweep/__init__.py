"""Parameter grids and Monte Carlo studies on Dask, one table row per case."""
