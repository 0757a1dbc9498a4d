"""Smoke test of ``reproduce zhang-transport --quick`` (about 20 s once compiled)."""

from __future__ import annotations

import json

import pytest


@pytest.mark.slow
def test_reproduce_quick(tmp_path):
    from evobrains.experiments.reproduce import reproduce

    claims = reproduce("zhang-transport", tmp_path / "zt", seeds=1, quick=True, progress=False)
    out = tmp_path / "zt"
    data = json.loads((out / "claims.json").read_text())
    assert (
        {c["id"] for c in data}
        == {c.id for c in claims}
        == {"fitness-rises", "evolved-team-better", "herding", "som-settles"}
    )
    extra = json.loads((out / "measurements.json").read_text())
    assert [m["id"] for m in extra] == ["rnn-lyapunov"]
    assert set(extra[0]["measured"]["evolved_learned"]) >= {"per_seed", "mean", "ci95"}
    assert all({"id", "claim", "measured", "passed"} <= set(c) for c in data)
    for name in ("fig8_paths", "fig9_fitness", "fig10_som_winner", "herding", "lyapunov"):
        assert (out / "figures" / f"{name}.png").is_file()
        assert (out / "figures" / f"{name}.svg").is_file()
    assert (out / "figures" / "evolved_team.gif").is_file()
    assert (out / "report.html").is_file()


def test_transport_variants_are_valid_configs():
    from evobrains.config import load_config
    from evobrains.experiments.zhang_transport.driver import PRESET, QUICK, VARIANTS

    assert VARIANTS["paper"] == []
    for overrides in VARIANTS.values():
        cfg = load_config(PRESET, [*overrides, *QUICK])
        assert 0 < cfg.sections["world"].s_saturation <= 1
    assert load_config(PRESET, VARIANTS["saturating-s"]).sections["world"].s_saturation == 0.5
