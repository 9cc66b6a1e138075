"""ipu.hardware."""
