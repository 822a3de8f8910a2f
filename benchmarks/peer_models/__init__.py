"""The Figure 2 closed loop built in each peer tool, for benchmarks/bench_peers.py.

Each module has ``available() -> bool`` and ``simulate() -> (t, q)``: the run from rest over
0..20 s, q sampled every 1 ms (arrays of shape (20001,) and (20001, 2)). The equations the
peers call are in ``figure2_equations`` (plain Python floats, one function per block).
"""
