"""What agents perceive: the See perceptor, the hear rules, each cycle's perception assembly."""
