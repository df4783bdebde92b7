"""The graph's shared plumbing: what every node of a ship SIL run agrees on (docs/graph.md)."""
