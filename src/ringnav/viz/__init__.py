"""Plots of trajectories (matplotlib, imported only here)."""
