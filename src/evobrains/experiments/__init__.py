"""Paper presets, the task registry and the ``reproduce`` drivers."""
