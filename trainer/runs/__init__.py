"""A training run: its settings and generation loop, its results folder and checkpoints, its report."""
