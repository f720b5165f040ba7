"""MuJoCo physics of the stub: the NAO model, the ODE-like motor and NaoWorld."""
