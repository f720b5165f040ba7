"""TFS gait generation and gait files."""
