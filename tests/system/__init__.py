"""System tests: whole diagrams against references (monolithic solves, independent tools)."""
