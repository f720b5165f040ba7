"""Beside training: the Gymnasium environment and video rendering of a trial."""
