"""Unit tests, one folder per subpackage of cosim (and blocks/ for the block library)."""
