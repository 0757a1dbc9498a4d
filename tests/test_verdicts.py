"""The claims registries and the generic evaluator: hand-computed verdicts, a rule changed in
a copy of a registry changes the verdict and the hash, and bad entries give one clear error."""

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

from evobrains.experiments.claims import read_claims, write_claims
from evobrains.experiments.statistics import clopper_pearson, effect_size
from evobrains.experiments.verdicts import judge, load_registry
from evobrains.params import ConfigError

STUDIES = Path(__file__).resolve().parents[1] / "src" / "evobrains" / "experiments"
REGISTRIES = sorted(STUDIES.glob("*/claims.toml"))

TOY = """
study = "toy"

[seeds.evaluation]
first = 200
count = 10
role = "verdicts only"

[[claim]]
id = "a-beats-b"
statement = "A beats B"
paper = "A is better than B."
section = "sec. 1"
unit = "seed"
sample.only = "one value per seed"

[[claim.condition]]
test = "mann_whitney_greater"
a = "x.a"
b = "x.b"
alpha = 0.05
source = "ours"
reason = "a one-sided test at 0.05"

[[claim]]
id = "high-enough"
statement = "A is high"
paper = "A reaches 10."
section = "sec. 2"
unit = "seed"
sample.only = "one value per seed"

[[claim.condition]]
test = "threshold"
value = "x.a"
of = "median"
op = ">="
threshold = 10
source = "paper"
quote = "A reaches 10"

[[claim.condition]]
test = "compare"
a = "x.a"
op = ">"
b = "x.b"
of = "mean"
source = "paper"
quote = "A is better than B"

[[claim]]
id = "most-seeds"
statement = "most seeds make it"
paper = "It works."
section = "sec. 3"
unit = "seed"
sample.only = "one value per seed"

[[claim.condition]]
test = "count"
where = [{ value = "x.a", op = ">=", threshold = 10 }, { value = "x.b", op = "<", threshold = 5 }]
share = 0.8
source = "ours"
reason = "eight in ten"
"""

A = [10, 11, 12, 13, 14]
B = [1, 2, 3, 4, 5]


@pytest.fixture
def toy(tmp_path):
    path = tmp_path / "claims.toml"
    path.write_text(TOY)
    return path


def by_id(claims):
    return {c.id: c for c in claims}


def test_each_registry_of_the_package_loads_and_says_whose_every_threshold_is():
    assert REGISTRIES, "no study keeps a claims registry"
    for path in REGISTRIES:
        reg = load_registry(path)
        assert reg.claims and len(reg.sha256) == 64
        for claim in reg.claims:
            assert claim.source in ("paper", "ours")
            for cond in claim.conditions:
                why = cond.spec.get("quote") or cond.spec.get("reason")
                assert cond.source in ("paper", "ours") and why.strip()


def test_hand_computed_verdicts(toy):
    reg = load_registry(toy)
    got = by_id(judge(reg, {"x.a": A, "x.b": B}, reading="only")[0])
    beats = got["a-beats-b"]
    # every A above every B: exact one-sided p = 1 / C(10, 5); A12 = 1; means differ by 9
    cond = beats.measured["conditions"][0]
    assert beats.passed and np.isclose(cond["p"], 1 / 252, rtol=0.2)
    assert cond["a12"] == 1.0 and cond["diff"] == 9.0 and cond["low"] <= 9.0 <= cond["high"]
    assert beats.source == "ours" and beats.rule.startswith("x.a > x.b (Mann-Whitney U")
    high = got["high-enough"]
    assert high.passed and high.source == "paper"
    assert high.measured["conditions"][0]["value"] == 12.0  # the median of A
    assert high.measured["conditions"][1]["a"] == 12.0 and high.measured["conditions"][1]["b"] == 3
    most = got["most-seeds"]
    # every A >= 10, and B < 5 in 4 of 5 seeds: 4 of 5 = 0.8, just enough
    assert most.passed and most.measured["conditions"][0]["count"] == 4
    assert most.deciding == {"share of units with x.a >= 10 and x.b < 5 >= 0.8": [4, 5]}


def test_a_condition_fails_its_claim(toy):
    reg = load_registry(toy)
    # the median of A falls to 9: high-enough fails on its first condition alone
    got = by_id(judge(reg, {"x.a": [9, 9, 9, 13, 14], "x.b": B}, reading="only")[0])
    first, second = got["high-enough"].measured["conditions"]
    assert not got["high-enough"].passed and not first["passed"] and second["passed"]
    assert not got["most-seeds"].passed  # 2 of 5 seeds, below 0.8
    # A below B: the test fails, and the claim with it
    assert not by_id(judge(reg, {"x.a": B, "x.b": A}, reading="only")[0])["a-beats-b"].passed


def test_a_changed_threshold_changes_verdict_and_hash(toy, tmp_path):
    before = load_registry(toy)
    changed = tmp_path / "changed.toml"
    changed.write_text(TOY.replace("threshold = 10\nsource", "threshold = 13\nsource"))
    after = load_registry(changed)
    assert after.sha256 != before.sha256
    m = {"x.a": A, "x.b": B}
    old = by_id(judge(before, m, reading="only")[0])["high-enough"]
    new = by_id(judge(after, m, reading="only")[0])["high-enough"]
    assert old.passed and not new.passed
    assert old.registry_sha256 == before.sha256 and new.registry_sha256 == after.sha256
    assert "x.a) >= 13" in new.rule


def test_the_capi_registry_copy_with_a_stricter_memory_rule(tmp_path):
    path = STUDIES / "capi_doya_2005" / "claims.toml"
    copy = tmp_path / "claims.toml"
    shutil.copy(path, copy)
    text = copy.read_text()
    assert 'of = "median"\nop = ">="\nthreshold = 0.8' in text
    copy.write_text(
        text.replace(
            'of = "median"\nop = ">="\nthreshold = 0.8', 'of = "median"\nop = ">="\nthreshold = 0.9'
        )
    )
    m = {"changing.memory_accuracy.lrnn": [0.85, 0.87, 0.9], "changing.memory_gain.lrnn": [0.3] * 3}
    orig, changed = load_registry(path), load_registry(copy)
    a = by_id(judge(orig, m, reading="archive")[0])["memory-encodes-goal"]
    b = by_id(judge(changed, m, reading="archive")[0])["memory-encodes-goal"]
    assert a.passed and not b.passed and a.registry_sha256 != b.registry_sha256


def test_a_claim_without_all_its_measurements_is_not_judged(toy):
    claims, missing = judge(load_registry(toy), {"x.a": A}, reading="only")
    assert missing == ["a-beats-b", "high-enough", "most-seeds"] and not claims


def test_claims_json_carries_rule_source_and_hash(toy, tmp_path):
    reg = load_registry(toy)
    claims, _ = judge(reg, {"x.a": A, "x.b": B}, reading="only")
    write_claims(tmp_path / "claims.json", claims)
    raw = json.loads((tmp_path / "claims.json").read_text())
    assert all({"rule", "source", "registry_sha256"} <= set(d) for d in raw)
    assert {d["source"] for d in raw} == {"paper", "ours"}
    back = read_claims(tmp_path / "claims.json")
    assert [c.rule for c in back] == [c.rule for c in claims]
    assert back[0].registry_sha256 == reg.sha256


def test_clopper_pearson_and_effect_size_by_hand():
    lo, hi = clopper_pearson(8, 10)
    assert np.isclose(lo, 0.4439, atol=1e-4) and np.isclose(hi, 0.9748, atol=1e-4)
    assert clopper_pearson(0, 10)[0] == 0.0 and clopper_pearson(10, 10)[1] == 1.0
    e = effect_size(np.array([1.0, 2.0]), np.array([2.0, 3.0]))
    # pairs: 1<2, 1<3, 2=2, 2<3 -> (0 + 0.5) / 4
    assert e["a12"] == 0.125 and e["diff"] == -1.0
    assert effect_size(np.array([1.0, 2.0]), np.array([2.0, 3.0])) == e  # seeded by the data


@pytest.mark.parametrize(
    "old, new, message",
    [
        ('test = "threshold"', 'test = "t_test"', "test: got 't_test'"),
        ('source = "paper"\nquote = "A reaches 10"', 'source = "paper"', "quote: got None"),
        ('op = ">="\nthreshold = 10', 'op = "=>"\nthreshold = 10', "op: got '=>'"),
        ('of = "median"', 'of = "mode"', "of: got 'mode'"),
        ("alpha = 0.05", 'alpha = "0.05"', "alpha: got '0.05'"),
        ('id = "high-enough"', 'id = "a-beats-b"', "id: got 'a-beats-b'"),
        ("share = 0.8", "share = 0.8\nlimit = 3", "got ['limit']"),
    ],
)
def test_a_bad_registry_entry_is_one_clear_error(tmp_path, old, new, message):
    assert old in TOY
    path = tmp_path / "claims.toml"
    path.write_text(TOY.replace(old, new, 1))
    with pytest.raises(ConfigError, match="claims.toml: ") as err:
        load_registry(path)
    assert message in str(err.value) and "allowed" in str(err.value)


def test_an_unreadable_registry_says_so(tmp_path):
    path = tmp_path / "claims.toml"
    path.write_text("[[claim]\nid = ")
    with pytest.raises(ConfigError, match="not a readable TOML file"):
        load_registry(path)


def test_the_batched_mann_whitney_p_is_scipys():
    from scipy import stats

    from evobrains.experiments.statistics import _mw_p_greater

    rng = np.random.default_rng(7)
    for _ in range(20):
        a = rng.integers(0, 6, rng.integers(3, 15)).astype(float)
        b = rng.integers(0, 6, rng.integers(3, 15)).astype(float)
        values = np.unique(np.concatenate([a, b]))
        ca = np.bincount(np.searchsorted(values, a), minlength=values.size)[None]
        cb = np.bincount(np.searchsorted(values, b), minlength=values.size)[None]
        want = stats.mannwhitneyu(a, b, alternative="greater", method="asymptotic").pvalue
        assert np.isclose(_mw_p_greater(ca, cb)[0], want, rtol=1e-9, atol=1e-12)


def test_seeds_for_power_by_construction():
    from evobrains.experiments.statistics import seeds_for_power

    apart = seeds_for_power(np.arange(10.0) + 100, np.arange(10.0), alpha=0.05)
    assert apart == 5  # every draw of A above every draw of B
    assert seeds_for_power(np.arange(10.0), np.arange(10.0), alpha=0.05) is None
    close = seeds_for_power(np.arange(10.0) + 2, np.arange(10.0), alpha=0.05)
    closer = seeds_for_power(np.arange(10.0) + 1, np.arange(10.0), alpha=0.05)
    assert 5 < close < closer  # a smaller difference needs more seeds


def test_a_failed_comparison_says_how_many_seeds_would_decide_it(toy):
    reg = load_registry(toy)
    a, b = [5, 7, 6, 9, 8], [4, 6, 7, 5, 8]
    beats = by_id(judge(reg, {"x.a": a, "x.b": b}, reading="only")[0])["a-beats-b"]
    cond = beats.measured["conditions"][0]
    assert not beats.passed and cond["units_for_80pct_power"] in (20, 30, 40, 60)
    assert "80 % power at" in beats.note
