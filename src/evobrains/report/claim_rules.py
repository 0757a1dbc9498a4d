"""A claim's rule as a reader checks it: each condition of its registry with its threshold,
whose threshold it is (the paper's, with the quote, or ours, with the reason) and what was
measured. Claims judged outside a registry have no conditions and show their note."""

from __future__ import annotations

from typing import Any

__all__ = ["condition_rows", "registry_line"]


def _num(x: Any) -> str:
    if isinstance(x, float):
        return f"{x:.3g}"
    return str(x)


def _measured(o: dict[str, Any]) -> str:
    if "p" in o:
        text = (
            f"p = {_num(o['p'])}; A12 = {_num(o['a12'])}; difference of means "
            f"{_num(o['diff'])} [{_num(o['low'])}, {_num(o['high'])}]"
        )
        if "units_for_80pct_power" in o:
            n = o["units_for_80pct_power"]
            text += (
                f"; 80 % power would need {n} seeds a side"
                if n
                else "; not decidable at 80 % power with 200 seeds a side"
            )
        return text
    if "count" in o:
        return (
            f"{o['count']} of {o['units']}; share's 95 % interval "
            f"[{_num(o['low'])}, {_num(o['high'])}]"
        )
    if "threshold" in o:
        return _num(o["value"])
    return f"{_num(o['a'])} vs {_num(o['b'])}"


def condition_rows(claim: Any) -> list[dict[str, str]]:
    """One row per condition: rule, source ("paper" / "ours (our threshold)"), why, measured,
    and whether it held."""
    rows = []
    for o in (claim.measured or {}).get("conditions", []):
        rows.append(
            {
                "rule": o["rule"],
                "source": "paper" if o["source"] == "paper" else "ours",
                "why": o.get("why", ""),
                "measured": _measured(o),
                "held": "yes" if o["passed"] else "no",
            }
        )
    return rows


def registry_line(claims: list[Any]) -> str:
    """Which registry judged the claims: its sha256 (one, or each when they differ)."""
    shas = sorted({getattr(c, "registry_sha256", "") for c in claims} - {""})
    if not shas:
        return ""
    return (
        "Judged by the claims registry with sha256 "
        + ", ".join(shas)
        + ". A threshold marked 'ours' is this project's reading of a qualitative sentence, "
        "not the paper's number."
    )
