"""The scenes graspio ships, as TOML files (see graspio.emulators.world.scene)."""
