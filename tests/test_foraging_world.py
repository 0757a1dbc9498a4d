"""The foraging world: params, bad input, layout, policies, task and presets."""

import json

import numpy as np
import pytest

from evobrains.brains import BrainParams
from evobrains.config import load_config, preset_names
from evobrains.evolution import ALGORITHMS, QualityDiversity
from evobrains.experiments.capi_doya_2005 import driver
from evobrains.params import ConfigError
from evobrains.tasks import TASKS
from evobrains.worlds.foraging import ForagingParams, ForagingProblem


def test_defaults_are_the_papers_reading():
    p = ForagingParams()
    assert (p.arena_size, p.landmark_size, p.min_distance, p.max_distance) == (5, 0.05, 1.8, 2.3)
    assert (p.view_angle, p.angle_noise, p.tactile_units, p.nest_reward) == (90, 0.05, 3, True)
    assert (p.steps, p.control_period, p.max_speed) == (2000, 0.05, 0.5)
    assert ForagingParams(control_period=0.09, physics_dt=0.01).substeps == 9


@pytest.mark.parametrize(
    "changes, key",
    [
        ({"view_angle": 0.0}, "view_angle"),
        ({"view_angle": 190.0}, "view_angle"),
        ({"physics_dt": 0.0}, "physics_dt"),
        ({"control_period": -0.05}, "control_period"),
        ({"physics_dt": 0.03}, "physics_dt"),  # does not divide 50 ms
        ({"physics_dt": 0.1}, "physics_dt"),  # longer than the control period
        ({"min_distance": 6.0, "max_distance": 7.0}, "min_distance"),  # no room
        ({"max_distance": 1.0}, "max_distance"),
        ({"reach_radius": 1.0}, "reach_radius"),
        ({"tactile_units": 4}, "tactile_units"),
        ({"environment": "moving"}, "environment"),
    ],
)
def test_bad_params_one_line_error(changes, key):
    with pytest.raises(ConfigError) as e:
        ForagingParams.from_dict(changes, prefix="world.")
    msg = str(e.value)
    assert msg.startswith(f"world.{key}: got") and "allowed:" in msg and "\n" not in msg


def test_unknown_key_suggests():
    with pytest.raises(ConfigError, match="did you mean 'view_angle'"):
        ForagingParams.from_dict({"view_angel": 90})


def test_infeasible_placement_is_a_config_error():
    p = ForagingParams(arena_size=2.0, min_distance=1.9, max_distance=1.9, reach_radius=0.1)
    with pytest.raises(ConfigError, match="min_distance"):
        ForagingProblem(p, BrainParams(), 0)


def _problem(**world):
    brain = world.pop("brain", "lrnn")
    return ForagingProblem(ForagingParams(**world), BrainParams(name=brain), 3)


def test_bad_genomes_and_seeds():
    pr = _problem()
    g = np.zeros((2, pr.layout.size))
    with pytest.raises(ValueError, match=r"allowed: \(N, 147\)"):
        pr.evaluate(np.zeros((2, 146)), np.zeros((2, 1), np.uint64))
    bad = g.copy()
    bad[1, 3] = np.nan
    with pytest.raises(ValueError, match="row 1 gene 3"):
        pr.evaluate(bad, np.zeros((2, 1), np.uint64))
    bad[1, 3] = np.inf
    with pytest.raises(ValueError, match="finite"):
        pr.evaluate(bad, np.zeros((2, 1), np.uint64))
    with pytest.raises(ValueError, match="seeds"):
        pr.evaluate(g, np.zeros((3, 1), np.uint64))


def test_layout_rule_and_fixed_per_run():
    a, b, c = _problem(), _problem(), ForagingProblem(ForagingParams(), BrainParams(), 4)
    np.testing.assert_array_equal(a.landmarks, b.landmarks)
    assert not np.array_equal(a.landmarks, c.landmarks)
    for pr in (a, c):
        pts = pr.landmarks[0]
        d = [np.linalg.norm(pts[i] - pts[j]) for i, j in ((0, 1), (0, 2), (1, 2))]
        assert all(1.8 <= x <= 2.3 for x in d)
        assert (pr.landmarks == pts).all()  # fixed: the same in all three phases


def test_changing_swap_and_relocate():
    sw = _problem(environment="changing")
    L = sw.landmarks
    np.testing.assert_array_equal(L[1], L[0][[1, 0, 2]])
    np.testing.assert_array_equal(L[2], L[0])
    rl = _problem(environment="changing", change="relocate")
    L = rl.landmarks
    np.testing.assert_array_equal(L[1][2], L[0][2])  # the nest stays
    assert not np.allclose(L[1][:2], L[0][:2])
    d = [np.linalg.norm(L[1][i] - L[1][j]) for i, j in ((0, 1), (0, 2), (1, 2))]
    assert all(1.8 - 1e-12 <= x <= 2.3 + 1e-12 for x in d)
    tr = sw.trace(None, 1, policy="idle")
    T = sw.consts.steps
    assert (tr["landmarks"][T // 3 - 1] == L[0]).all()
    assert (tr["landmarks"][T // 3] == sw.landmarks[1]).all()
    assert (tr["landmarks"][(2 * T) // 3] == L[0]).all()


@pytest.mark.parametrize("env", ["fixed", "changing"])
def test_scripted_policy_completes_the_sequence(env):
    pr = _problem(environment=env)
    f = pr.evaluate_policy("scripted", np.arange(50))
    assert f.min() >= 15, f  # many in-order visits in every episode
    tr = pr.trace(None, 7, policy="scripted")
    visits = tr["visit"][tr["visit"] >= 0]
    assert len(visits) >= 15 and (tr["reward"] >= 0).all()
    expected = [0, 2, 1, 2] * (len(visits) // 4 + 1)  # F, N, W, N
    assert visits.tolist() == expected[: len(visits)]


def test_idle_policy_scores_at_most_zero():
    pr = _problem()
    assert (pr.evaluate_policy("idle", np.arange(100)) <= 0).all()


def test_nest_start_and_no_nest_reward():
    tr = _problem(sequence_start="nest").trace(None, 7, policy="scripted")
    v = tr["visit"][tr["visit"] >= 0]
    assert v[:4].tolist() == [2, 0, 2, 1]
    tr = _problem(nest_reward=False, tactile_units=2).trace(None, 7, policy="scripted")
    nest_steps = tr["visit"] == 2
    assert nest_steps.any() and (tr["reward"][nest_steps] == 0).all()
    assert tr["inputs"].shape[1] == 6


def test_trace_format():
    pr = _problem(lifetime=5.0)
    g = pr.layout.random(np.random.default_rng(0), 1)[0]
    tr = pr.trace(g, 11)
    d = pr.brain.decode(g, pr.layout)
    T = 100
    shapes = {
        "t": (T,), "pose": (T, 3), "inputs": (T, 7), "hidden": (T, d["n_hidden"]),
        "memory": (T, d["n_memory"]), "outputs": (T, 2), "reward": (T,), "goal": (T,),
        "visit": (T,), "landmarks": (T, 3, 2),
    }  # fmt: skip
    for k, s in shapes.items():
        assert tr[k].shape == s, k
    assert isinstance(tr["fitness"], float) and tr["fitness"] == tr["reward"].sum()
    assert set(np.unique(tr["memory"])) <= {0.0, 1.0}


def test_spec_docstring_headings():
    doc = ForagingProblem.__doc__
    for h in ("Description", "Observations", "Actions", "Rewards", "Start", "End", "Arguments"):
        assert f"## {h}" in doc


def test_task_presets_and_describe():
    assert "foraging" in TASKS
    names = [n for n in preset_names() if n.startswith("foraging-")]
    algorithm = {n: load_config(n).run.algorithm for n in names}
    beyond = [n for n in names if "-strong" in n or "-ribs" in n]  # not GAOT's budget
    # the searches beyond the paper's GA are the quality-diversity ones, pyribs' under -ribs
    assert beyond == [n for n in names if issubclass(ALGORITHMS[algorithm[n]][1], QualityDiversity)]
    assert all((algorithm[n] == "ribs_cma_me") == ("-ribs" in n) for n in beyond)
    names = [n for n in names if n not in beyond]
    # the others are the paper's GA, one preset for each arm the reproduction runs
    assert set(names) == {arm.preset for arm in driver.ARMS}
    assert {algorithm[n] for n in names} == {"gaot"}
    for n in names:
        c = load_config(n)
        assert (c.run.population, c.run.generations) == (500, 100)
        assert c.algorithm.functional_mutation
    c = load_config("foraging-lrnn-changing-2tactile")
    assert (c.sections["world"].tactile_units, c.sections["world"].nest_reward) == (2, False)
    pr = TASKS["foraging"].build(c.sections, 3)
    assert pr.layout.size == 137
    g = pr.layout.random(np.random.default_rng(0), 1)[0]
    d = json.loads(json.dumps(pr.describe(g)))
    assert d["brain"] == "lrnn" and len(d["w_ih"]) == 6 and len(d["w_ih"][0]) == d["n_hidden"]
    with pytest.raises(ConfigError, match="world.view_angle"):
        load_config("foraging-ffnn-fixed", ["world.view_angle=0"])


def test_batched_traces_are_the_single_episode_traces():
    """One rollout of three episodes gives each episode's trace as a rollout of one does."""
    pr = ForagingProblem(ForagingParams(lifetime=5.0, environment="changing"),
                         BrainParams(name="lrnn"), 1)  # fmt: skip
    g = pr.layout.random(np.random.default_rng(3), 1)[0]
    many = pr.traces(g, [5, 9, 11])
    for seed, tr in zip((5, 9, 11), many):
        one = pr.trace(g, seed)
        assert one.keys() == tr.keys()
        for k in one:
            np.testing.assert_array_equal(np.asarray(one[k]), np.asarray(tr[k]))


def test_training_swaps_alternate_the_layout_in_training_specs_only():
    from evobrains.tasks import build_problem

    cfg = load_config("foraging-lrnn-changing", ["training.swaps=5", "world.lifetime=20"])
    train, test = (build_problem(cfg.problem_spec(training=t)) for t in (True, False))
    T = train.consts.steps
    assert train.consts.swaps == 5 and test.consts.swaps == 0
    g = train.layout.random(np.random.default_rng(0), 1)[0]
    food = [p.trace(g, 7)["landmarks"][:, 0] for p in (train, test)]  # food's place per step
    moved = [np.flatnonzero(np.any(f[1:] != f[:-1], axis=1)) + 1 for f in food]
    assert moved[0].tolist() == [-(-k * T // 6) for k in range(1, 6)]  # five, evenly spaced
    assert moved[1].tolist() == [T // 3, (2 * T) // 3]  # the paper's: at T/3, back at 2T/3
    with pytest.raises(ConfigError, match="training.swaps: got 2; allowed: 0 unless"):
        TASKS["foraging"].check(load_config("foraging-lrnn-fixed", ["training.swaps=2"]))


def test_an_empty_batch_scores_no_rows():
    """Packing takes a batch of no genomes (an algorithm may ask for none)."""
    from evobrains.tasks import build_problem

    for preset in ("foraging-lrnn-changing", "foraging-grnn-fixed", "foraging-ffnn-fixed"):
        pr = build_problem(load_config(preset, [], seed=0).problem_spec(training=True))
        fit = pr.evaluate(np.zeros((0, pr.layout.size)), np.zeros((0, 3), dtype=np.uint64))
        assert fit.shape == (0, 3)
