"""Joint control (PD on the server's velocity motors)."""
