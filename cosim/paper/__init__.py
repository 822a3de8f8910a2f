"""The 1990 paper (Chen & Papavassilopoulos) as an application: reproduce its Section 6."""

#: how the plant starts (``cosim reproduce --init``): here, not in ``configurations``, so
#: that ``cosim --help`` builds its parser without importing dataclasses
INITS = ("rest", "trajectory")
