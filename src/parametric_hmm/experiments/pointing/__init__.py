"""Benchmark: recognising where real people point (the VR pointing capture)."""
