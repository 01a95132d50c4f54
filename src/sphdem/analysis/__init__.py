"""Gauges, profiles and error norms computed from a simulation's state or its run directory."""
