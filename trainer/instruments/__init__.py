"""The sim-vs-real instrument: gait sets, controllers, the comparison of two servers, low-level and handshake probes."""
