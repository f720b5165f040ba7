"""Workers that walk a run's trials: one worker's spec and loop, the local process pool, the Dask back end."""
