"""The pybullet world behind the emulators: the one place that imports pybullet."""
