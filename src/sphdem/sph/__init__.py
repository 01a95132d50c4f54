"""Weakly compressible SPH: kernels, equation of state, rheology and the pair-loop drivers."""
