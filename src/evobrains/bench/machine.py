"""The CPU a benchmark ran on: the same kernel runs 3-4x apart on two CPUs of one name, so a
figure without its CPU model and vector width means little."""

from __future__ import annotations

import os
import platform
from pathlib import Path
from typing import Any

__all__ = ["cpu_info"]

# the vector extensions that decide how many agents one instruction holds
_SIMD = ("sse4_2", "avx", "avx2", "fma", "avx512f", "avx512dq", "avx512vl")


def cpu_info(cpuinfo: str | None = None) -> dict[str, Any]:
    """Model name, family/model/stepping, vendor, SIMD flags and logical CPUs, from
    ``/proc/cpuinfo`` where there is one (``cpuinfo``: its text, for tests), else from
    :mod:`platform`. ``vector_bits``: the widest double-precision vectors the flags offer."""
    text = cpuinfo
    if text is None:
        path = Path("/proc/cpuinfo")
        text = path.read_text(encoding="utf-8", errors="replace") if path.is_file() else ""
    first: dict[str, str] = {}
    for line in text.splitlines():
        if not line.strip():
            if first:
                break
            continue
        key, _, value = line.partition(":")
        first.setdefault(key.strip(), value.strip())
    flags = set(first.get("flags", "").split())
    simd = [f for f in _SIMD if f in flags]
    bits = 512 if "avx512f" in flags else 256 if "avx" in flags else 128 if flags else 0
    return {
        "model": first.get("model name") or platform.processor() or platform.machine(),
        "vendor": first.get("vendor_id", ""),
        "family_model_stepping": "/".join(
            first.get(k, "?") for k in ("cpu family", "model", "stepping")
        )
        if first
        else "",
        "simd": simd,
        "vector_bits": bits,
        "logical_cpus": os.cpu_count(),
    }
