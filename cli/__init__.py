"""ipu.cli."""
