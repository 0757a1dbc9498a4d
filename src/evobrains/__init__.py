"""evobrains: evolve and actively train neural controllers ("brains") for simulated robots."""

__version__ = "0.1.0"
