"""The ``reproduce`` registry: a paper name -> the package that reproduces it.

A paper's package (``experiments/<paper>/``: ``driver``, ``claims``, ``figures``, ``explain``)
exports ``reproduce(out_dir, *, seeds, seed_base, quick, backend, progress, address, workers)
-> list[Claim]``, which writes its run directories, figures, ``claims.json`` and
``report.html`` under ``out_dir``, and ``build_report(out_dir)``, which rebuilds them from the
runs. Seeds default per paper (``DEFAULT_SEEDS``, ``QUICK_SEEDS``). ``address`` and
``workers`` are the Ray cluster's, for ``backend="ray"``.

A driver may also offer named variants: a ``VARIANTS`` mapping (name -> overrides) and a
``variant`` keyword on its ``reproduce``. ``variant`` is passed on only to such drivers; for
any other it is an error, as is a name the driver does not know.
"""

from __future__ import annotations

import importlib
import inspect
from pathlib import Path
from typing import Any

from ..params import ConfigError, suggest

__all__ = ["REPRODUCERS", "reproduce", "variants"]

REPRODUCERS = {
    "capi-doya-2005": "evobrains.experiments.capi_doya_2005",
    "zhang-arm": "evobrains.experiments.zhang_arm",
    "zhang-transport": "evobrains.experiments.zhang_transport",
}


def driver(paper: str) -> Any:
    if paper not in REPRODUCERS:
        raise ConfigError(
            f"PAPER: got {paper!r}{suggest(paper, list(REPRODUCERS))}; "
            f"allowed: {', '.join(REPRODUCERS)}"
        )
    try:
        return importlib.import_module(REPRODUCERS[paper])
    except ModuleNotFoundError as e:
        if e.name == REPRODUCERS[paper]:
            raise ConfigError(f"PAPER: {paper!r} is not available in this version") from None
        raise


def reproduce(
    paper: str,
    out_dir: str | Path,
    *,
    seeds: int | None = None,
    seed_base: int = 0,
    quick: bool = False,
    backend: str = "local",
    progress: bool = True,
    variant: str | None = None,
    arms: tuple[str, ...] | None = None,
    compare: str | None = None,
    address: str = "",
    workers: int = 0,
) -> list:
    """Reproduce ``paper`` into the new or empty directory ``out_dir``; its claims.

    ``backend``: 'local' or 'ray' (whole runs side by side on the Ray cluster at ``address``,
    'auto' or HOST:PORT, '' = a local Ray instance with ``workers`` CPUs, 0 = all).
    """
    mod = driver(paper)
    extra = {} if variant is None else {"variant": check_variant(mod, paper, variant)}
    if arms is not None:
        if "arms" not in inspect.signature(mod.reproduce).parameters:
            raise ConfigError(
                f"--arms: got {','.join(arms)!r}; allowed: none ({paper} has no arms)"
            )
        extra["arms"] = tuple(arms)
    if compare is not None:
        if "compare" not in inspect.signature(mod.reproduce).parameters:
            raise ConfigError(f"--compare: got {compare!r}; allowed: none ({paper} compares none)")
        extra["compare"] = compare
    if seeds is None:
        seeds = getattr(mod, "QUICK_SEEDS", 2) if quick else getattr(mod, "DEFAULT_SEEDS", 3)
    if seeds < 1:
        raise ConfigError(f"--seeds: got {seeds}; allowed: an integer >= 1")
    if seed_base < 0:
        raise ConfigError(f"--seed-base: got {seed_base}; allowed: an integer >= 0")
    out = Path(out_dir)
    if out.exists() and (not out.is_dir() or any(out.iterdir())):
        raise ConfigError(f"--out: got {str(out)!r}; allowed: a new or empty directory")
    out.mkdir(parents=True, exist_ok=True)
    return mod.reproduce(
        out,
        seeds=seeds,
        seed_base=seed_base,
        quick=quick,
        backend=backend,
        progress=progress,
        address=address,
        workers=workers,
        **extra,
    )


def variants(mod: Any) -> tuple[str, ...]:
    """The variant names a driver module offers (empty: it takes no ``variant``)."""
    if "variant" not in inspect.signature(mod.reproduce).parameters:
        return ()
    return tuple(getattr(mod, "VARIANTS", {}))


def check_variant(mod: Any, paper: str, variant: str) -> str:
    names = variants(mod)
    if not names:
        raise ConfigError(f"--variant: got {variant!r}; allowed: none ({paper} has no variants)")
    if variant not in names:
        raise ConfigError(
            f"--variant: got {variant!r}{suggest(variant, list(names))}; "
            f"allowed: {', '.join(names)}"
        )
    return variant
