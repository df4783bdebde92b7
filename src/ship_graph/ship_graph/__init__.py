"""The graph's shared plumbing: what every node of a ship SIL run agrees on (README.md)."""
