"""ipu.runtime."""
