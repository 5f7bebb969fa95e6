"""Post-processing: time-series plots and off-screen renders of a run directory."""
