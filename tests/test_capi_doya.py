import json

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from evobrains.experiments.capi_doya_2005 import claims as an
from evobrains.experiments.reproduce import reproduce
from evobrains.worlds import foraging as fw


def synthetic_trace(goal, visit, memory, fitness=0.0):
    return {
        "goal": np.array(goal),
        "visit": np.array(visit),
        "memory": np.array(memory, dtype=float),
        "fitness": fitness,
    }


def test_episode_stats_counts_visits_against_the_goal():
    tr = synthetic_trace(
        goal=[0, 0, 2, 2, 1, 1, 2, 0],
        visit=[-1, 0, -1, 1, 1, -1, 2, 0],
        memory=np.zeros((8, 1)),
        fitness=3.0,
    )
    s = fw.episode_stats(tr)
    assert s["correct_visits"] == 4 and s["wrong_visits"] == 1
    assert s["in_order_fraction"] == pytest.approx(0.8)
    assert s["cycles"] == 1


def test_t_rise():
    gen = np.arange(1, 11)
    curve = np.array([0, 5, 9, 9.5, 10, 10, 10, 10, 10, 10], dtype=float)
    assert an.t_rise(curve, gen) == 3  # 9 >= 0 + 0.9 * 10
    assert an.t_rise(np.ones(10), gen) == 1


def test_memory_code_accuracy_perfect_and_uninformative():
    rng = np.random.default_rng(0)
    goals = [rng.integers(0, 3, 200) for _ in range(4)]
    coded = [synthetic_trace(g, -np.ones(200, int), np.eye(3)[g]) for g in goals]
    r = an.memory_code_accuracy(coded)
    assert r["accuracy"] == 1.0 and r["baseline"] < 0.5
    blank = [synthetic_trace(g, -np.ones(200, int), np.zeros((200, 2))) for g in goals]
    r = an.memory_code_accuracy(blank)
    assert r["accuracy"] == pytest.approx(r["baseline"])


def _readable_memory_code_accuracy(traces, key="goal"):
    """The twin of claims.memory_code_accuracy: a Counter table, fitted and scored by loops."""
    from collections import Counter

    def labels(tr):
        return tr["goal"] if key == "goal" else tr["seq_pos"]

    def patterns(tr):
        return [tuple(r) for r in (tr["memory"] >= 0.5).astype(int)]

    half = max(1, len(traces) // 2)
    acc, base = [], []
    for fit_on, test_on in [(traces[:half], traces[half:]), (traces[half:], traces[:half])]:
        if not fit_on or not test_on:
            continue
        table = {}
        for tr in fit_on:
            for p, y in zip(patterns(tr), labels(tr), strict=True):
                table.setdefault(p, Counter())[int(y)] += 1
        prior = Counter(int(y) for tr in fit_on for y in labels(tr)).most_common(1)[0][0]
        hits = base_hits = total = 0
        for tr in test_on:
            for p, y in zip(patterns(tr), labels(tr), strict=True):
                hits += (table[p].most_common(1)[0][0] if p in table else prior) == y
                base_hits += prior == y
                total += 1
        acc.append(hits / total)
        base.append(base_hits / total)
    return {"accuracy": float(np.mean(acc)), "baseline": float(np.mean(base))}


@pytest.mark.parametrize(
    "n_traces, steps, units, key",
    [
        (1, 30, 2, "goal"),
        (4, 50, 3, "goal"),
        (5, 40, 5, "phase"),
        (20, 12, 1, "goal"),
        (3, 20, 0, "goal"),
    ],  # fmt: skip
)
def test_memory_code_accuracy_matches_its_readable_twin(n_traces, steps, units, key):
    # short traces and few patterns: many ties, unseen patterns in the scored half
    rng = np.random.default_rng(n_traces * 100 + units)
    for _ in range(20):
        trs = []
        for _ in range(n_traces):
            g = rng.integers(0, 3, steps)
            tr = synthetic_trace(g, -np.ones(steps, int), rng.random((steps, units)) ** 3)
            tr["seq_pos"] = rng.integers(0, 4, steps)
            trs.append(tr)
        got, want = an.memory_code_accuracy(trs, key=key), _readable_memory_code_accuracy(trs, key)
        np.testing.assert_equal(got, want)  # NaN for NaN: one trace leaves no fold


def test_sequence_position_tells_the_two_nests_apart():
    tr = {"goal": np.array([0, 2, 2, 1, 2, 0])}
    assert an.seq_pos(tr).tolist() == [0, 1, 1, 2, 3, 0]
    assert an.seq_pos({"goal": np.array([2, 2, 1, 2])}).tolist() == [1, 1, 2, 3]  # food first


def _readable_seq_pos(goal):
    pos, last_fw = [], fw.FOOD
    for g in goal:
        if g in (fw.FOOD, fw.WATER):
            last_fw = g
            pos.append(0 if g == fw.FOOD else 2)
        else:
            pos.append(1 if last_fw == fw.FOOD else 3)
    return pos


@given(st.lists(st.integers(0, 2), max_size=60))
def test_sequence_position_matches_a_readable_loop(goal):
    got = an.seq_pos({"goal": np.array(goal, dtype=np.int64)})
    assert got.dtype == np.int64 and got.tolist() == _readable_seq_pos(goal)


@pytest.mark.slow
@pytest.mark.ci
def test_quick_reproduction_writes_everything(tmp_path):
    out = tmp_path / "cd"
    claims = reproduce("capi-doya-2005", out, seeds=2, quick=True, progress=False)
    ids = {c.id for c in claims}
    assert ids == {
        "changing-order",
        "convergence",
        "fixed-environment",
        "memory-encodes-goal",
        "two-tactile",
        "hardware-90ms",
        "sequence-evolved",
    }
    data = json.loads((out / "claims.json").read_text())
    keys = {"id", "claim", "measured", "passed", "rule", "source", "registry_sha256"}
    assert all(set(d) >= keys for d in data)
    # every claim judged by the study's registry; each has at least one threshold of ours
    from evobrains.experiments.capi_doya_2005.registry import REGISTRY

    assert {d["registry_sha256"] for d in data} == {REGISTRY.sha256}
    assert {d["id"]: d["source"] for d in data if d["source"] != "ours"} == {}
    for name in (
        "fig4_5_fixed_trajectories",
        "fig6_fitness_changing",
        "fig7_changing_trajectories",
        "fig8_lrnn_activations",
        "fig9_lrnn_memory_hinton",
        "fig10_two_tactile",
    ):
        assert (out / "figures" / f"{name}.png").stat().st_size > 1000
        assert (out / "figures" / f"{name}.svg").is_file()
    assert (out / "figures" / "lrnn_changing.gif").stat().st_size > 1000
    html = (out / "report.html").read_text()
    assert html.count("data:image/png;base64,") >= 9 and "data:image/gif;base64," in html
    assert len(list((out / "runs").iterdir())) == 18
    # the levels cover the 2-tactile environment: the LRNN's own construction, the others'
    # the pose memory without its nest rule
    lv = json.loads((out / "levels.json").read_text())
    assert lv["2tactile-lrnn"]["certificate"]["fitness"] > 5
    assert lv["2tactile-lrnn"]["certificate"]["constructions"] == {"own": 2}
    assert lv["2tactile-grnn"]["certificate"]["constructions"] == {"pose memory": 2}
    why = json.loads((out / "explanations.json").read_text())
    assert "an LRNN can use it: its certificate" in why["two-tactile"]
    # the report rebuilds from the run directories alone, with the same claims
    (out / "report.html").unlink()
    from evobrains.cli import main

    assert main(["report", str(out)]) == 0
    assert (out / "report.html").is_file()
    assert json.loads((out / "claims.json").read_text()) == data
    # a seed still to finish (a reproduction in progress): the claims reading its arm wait
    import shutil

    shutil.rmtree(out / "runs" / "changing-lrnn-seed1")
    assert main(["report", "--quiet", str(out)]) == 0
    left = {d["id"] for d in json.loads((out / "claims.json").read_text())}
    assert left == {"fixed-environment", "two-tactile"}
    md = (out / "report.md").read_text()
    assert "or not all of their seeds have finished): changing-order, convergence" in md
    assert "memory-encodes-goal, hardware-90ms, sequence-evolved" in md
    assert "So far 17 of its 18 runs" in md
    assert "[ours]" in md and "Judged by the claims registry with sha256" in md


def test_nest_alternation():
    F, W, N = fw.FOOD, fw.WATER, fw.NEST
    assert fw.nest_alternation(np.array([F, N, W, N, F, N, W])) == 1.0  # the sequence
    assert fw.nest_alternation(np.array([F, N, W, F, N, W, F, N, W])) == 0.0  # a loop
    assert np.isnan(fw.nest_alternation(np.array([F, N, W])))
    # staying on (re-entering) the nest is one stay
    assert fw.nest_alternation(np.array([F, N, N, W, N, F])) == 1.0


def test_variants_default_is_the_paper():
    from evobrains.experiments.capi_doya_2005 import driver as capi_doya
    from evobrains.experiments.reproduce import driver, variants

    assert capi_doya.resolve_variant("paper").overrides == ()
    assert capi_doya.DEFAULT_VARIANT == "paper"
    assert variants(driver("capi-doya-2005")) == ("paper", "strong")
    assert variants(driver("zhang-arm")) == ("fair", "as-read")
    assert variants(driver("zhang-transport")) == ("paper", "saturating-s")
    # every robust override is a valid key of every arm's config
    from evobrains.config import load_config

    for arm in capi_doya.ARMS:
        robust = capi_doya.resolve_variant("robust").overrides
        cfg = load_config(arm.preset, [*arm.overrides, *robust])
        assert cfg.to_dict()["gaot"]["reevaluate"] is True


@pytest.mark.parametrize(
    "paper, variant, message",
    [
        ("capi-doya-2005", "strnog", "did you mean 'strong'"),
        ("zhang-arm", "robust", "allowed: fair, as-read"),
    ],
)
def test_bad_variant_is_one_clear_error(tmp_path, paper, variant, message):
    from evobrains.params import ConfigError

    out = tmp_path / "x"
    with pytest.raises(ConfigError, match=message):
        reproduce(paper, out, variant=variant, quick=True, progress=False)
    assert not out.exists()  # nothing written


def test_cli_variant_is_passed_through(tmp_path, monkeypatch, capsys):
    import evobrains.experiments.capi_doya_2005 as cd
    from evobrains.cli import main

    seen = {}

    def fake(out_dir, *, variant="paper", **kw):
        seen.update(kw, variant=variant)
        return []

    monkeypatch.setattr(cd, "reproduce", fake)
    assert (
        main(["reproduce", "capi-doya-2005", "--variant", "strong", "--out", str(tmp_path / "o")])
        == 0
    )
    assert seen["variant"] == "strong-portfolio-long"  # the variant file it names
    seen.clear()
    out = str(tmp_path / "f")
    assert main(["reproduce", "capi-doya-2005", "--variant-file", "robust", "--out", out]) == 0
    assert seen["variant"] == "robust" and "variant_file" not in seen  # the study's own file
    seen.clear()
    assert main(["reproduce", "capi-doya-2005", "--out", str(tmp_path / "p")]) == 0
    assert seen["variant"] == "paper"  # the driver's default
    assert (
        main(["reproduce", "zhang-arm", "--variant", "robust", "--out", str(tmp_path / "q")]) == 2
    )
    assert "allowed: fair, as-read" in capsys.readouterr().err
