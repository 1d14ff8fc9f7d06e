"""PyBullet simulation: the peg-in-hole environment, its assets and a roll-out runner."""
