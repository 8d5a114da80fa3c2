"""Simulation: the tasks' desired paths, the plant, the runs and their figures."""
