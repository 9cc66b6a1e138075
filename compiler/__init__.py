"""ipu.compiler."""
