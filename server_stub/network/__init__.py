"""The stub's sockets and ports: listeners, agent-port connections, the monitor port."""
