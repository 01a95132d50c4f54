"""The application on top of the solver: the command line, reports, sweeps, benchmarks."""
