"""Analysis of recorded runs: metrics, plots, reports. Pure functions over arrays read from bags."""
