"""The simulated world: truth targets, Dubins UAVs flown by a line-of-sight autopilot, sensors."""
