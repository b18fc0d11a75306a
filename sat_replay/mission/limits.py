"""The sizes a mission may have at most, light to import: the parameter ranges read them."""

MAX_STEPS = 1_000_000
"""Steps of dt in a mission at most (a day at dt = 0.1 s is 864 000): the loop's work and its
log grow with the steps, so a configuration asking for more is refused, not run for days."""
MAX_MAP_CELLS = 1_000_000
"""Cells of the probability map at most (the area over FOV-sized cells): a map is a few arrays
of this many floats, stepped every ``map_step_s``."""
