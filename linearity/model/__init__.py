"""The model layer: robots, URDF checks, packages."""
