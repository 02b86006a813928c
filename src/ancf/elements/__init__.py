"""Finite elements: metadata plus pure compiled kernels."""
