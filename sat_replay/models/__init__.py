"""Models of the world: near-constant-velocity targets, the Dubins UAV, the FOV sensor."""
