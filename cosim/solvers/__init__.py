"""Running a diagram: the engine choice, the generated, interpreted and compiled engines, scipy."""
