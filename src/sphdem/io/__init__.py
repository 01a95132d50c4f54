"""Run-directory outputs: time series, ParaView files, checkpoints, summary."""
