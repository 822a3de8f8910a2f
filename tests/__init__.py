"""The test suite: tests/unit/ (one folder per subpackage of cosim, and blocks/) and
tests/system/ (whole diagrams against references). Folders are packages so that test files
of the same name in different folders do not collide."""
