"""Linear analysis: linearisation of blocks, groups and the loop, and LTI reports (python-control)."""
