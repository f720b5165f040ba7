"""Trial engines: a trial over sockets on a server (stub or real) or in one process on the stub's
physics; the monitor client; the real-server launcher."""
