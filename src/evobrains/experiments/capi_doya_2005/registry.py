"""The Capi & Doya claims registry (``claims.toml``), loaded once: sentences, measurements,
rules and their sources, and the seed sets."""

from __future__ import annotations

from pathlib import Path

from ..verdicts import load_registry

__all__ = ["REGISTRY"]

REGISTRY = load_registry(Path(__file__).with_name("claims.toml"))
