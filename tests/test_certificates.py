"""Capacity certificates: in bounds, scoring what they promise through the compiled kernel,
and the same episodes by the reference twin."""

import numpy as np
import pytest

from evobrains.experiments.capi_doya_2005.certificates import CERTIFICATES, certificate_for
from evobrains.experiments.capi_doya_2005.levels import env_problem
from evobrains.interop import problem_for
from evobrains.seeding import held_out_seeds

# (brain, environment) -> least mean fitness and nest alternation over layouts 1-3 x 20
# held-out episodes; measured: lrnn 17.0 / 1.00 (both), grnn 14.9 fixed, 13.6 changing, 0.99,
# ffnn 17.3 / 0.96 fixed (layouts 1-3, all of handedness +1: its mirrored genome), 7.75 / 0.60
# changing (the swap reverses the handedness its pose memory relies on); lrnn with 2 tactile
# units 7.55 / 1.00 (its scripted ceiling there: about 11.8, nest visits earn nothing), the
# FFNN's rules without their nest step there 2.0 / 0.56
FLOORS = {
    ("ffnn", "2tactile"): (1.0, 0.5),
    ("lrnn", "2tactile"): (6.5, 0.95),
    ("lrnn", "changing"): (15.0, 0.95),
    ("lrnn", "fixed"): (15.0, 0.95),
    ("grnn", "changing"): (11.5, 0.9),
    ("grnn", "fixed"): (12.5, 0.9),
    ("ffnn", "fixed"): (15.0, 0.9),
    ("ffnn", "changing"): (5.0, 0.45),
}


@pytest.mark.parametrize("brain,env", sorted(FLOORS))
def test_certificate_scores(brain, env):
    fits, alts = [], []
    for seed in (1, 2, 3):
        pr = env_problem(env, brain, seed=seed)
        g = certificate_for(brain, pr.landmarks, pr.world.n_inputs)
        assert np.all(g >= pr.layout.low) and np.all(g <= pr.layout.high)
        ts = held_out_seeds(seed, 20)
        f, counts = pr.evaluate_visits(np.repeat(g[None], 20, axis=0), ts[:, None])
        fits.append(f.mean())
        c = counts.sum(axis=(0, 1))
        alts.append(c[3] / c[2])
    lo_fit, lo_alt = FLOORS[(brain, env)]
    assert np.mean(fits) >= lo_fit and np.mean(alts) >= lo_alt, (fits, alts)


@pytest.mark.parametrize("brain,env", [*((b, "changing") for b in (*sorted(CERTIFICATES), "ffnn")),
                                       ("lrnn", "2tactile")])  # fmt: skip
def test_certificate_matches_reference_twin(brain, env):
    pr = env_problem(env, brain, seed=1)
    g = certificate_for(brain, pr.landmarks, pr.world.n_inputs)
    seed = int(held_out_seeds(1, 1)[0])
    fast = pr.trace(g, seed)
    ref = pr.reference_trace(g, seed)
    assert fast["fitness"] == ref["fitness"] and fast["fitness"] > 5
    assert np.array_equal(fast["visit"], ref["visit"])


def _gains_of(genomes):
    """The six motor gains as lrnn_certificate writes them (w_ho rows of match, angle, const)."""
    from evobrains.brains import lrnn

    lay = lrnn.layout(7, 2)
    w = genomes[:, lay.slice("w_ho")].reshape(-1, *lay.segment("w_ho").shape)
    return np.stack([w[:, 0, 0], w[:, 3, 0], w[:, 4, 0], w[:, 0, 1], w[:, 3, 1], w[:, 4, 1]], 1)


def test_tune_gains_finds_a_known_optimum_inside_the_bounds():
    from evobrains.experiments.capi_doya_2005.certificates import MotorGains, tune_gains

    target = np.array([3.0, -1.5, 8.0, 9.5, 2.0, -4.0])
    calls = []

    def score(genomes):
        calls.append(len(genomes))
        return -np.sum((_gains_of(genomes) - target) ** 2, axis=1)

    gains, best = tune_gains(score, np.random.default_rng(7), iterations=40)
    x = np.array([gains.match_l, gains.angle_l, gains.const_l,
                  gains.match_r, gains.angle_r, gains.const_r])  # fmt: skip
    assert np.all(np.abs(x) <= 10) and np.abs(x - target).max() < 0.3, x
    assert best == pytest.approx(-np.sum((x - target) ** 2))
    assert calls == [1] + [12] * 40  # the defaults, then one population per iteration
    # the same generator state gives the same gains; the defaults are kept when nothing beats them
    again, _ = tune_gains(score, np.random.default_rng(7), iterations=40)
    assert again == gains
    default = MotorGains()
    kept, _ = tune_gains(
        lambda g: -np.abs(_gains_of(g) - _gains_of(CERTIFICATES["lrnn"]()[None])).sum(axis=1),
        np.random.default_rng(1),
        iterations=3,
    )
    assert kept == default


def test_ffnn_certificate_in_layouts_of_both_handednesses():
    from evobrains.experiments.capi_doya_2005.pose_memory import handedness

    for seed, hand, floor in ((0, -1, 17.0), (5, -1, 16.0), (1, 1, 15.0)):  # 19.05, 17.9, 16.65
        pr = problem_for("foraging-ffnn-fixed", seed=seed)
        assert handedness(pr.landmarks[0]) == hand
        ts = held_out_seeds(seed, 20)
        g = np.repeat(certificate_for("ffnn", pr.landmarks)[None], 20, axis=0)
        assert pr.evaluate(g, ts[:, None]).mean() >= floor


@pytest.mark.parametrize("env", ["fixed", "changing", "2tactile"])
@pytest.mark.parametrize("seed", [5, 1])  # handedness -1 and +1
def test_the_ffnn_embedded_in_grnn_and_lrnn_is_the_same_controller(env, seed):
    from evobrains.experiments.capi_doya_2005.certificates import certificates_for

    ts = held_out_seeds(seed, 2)
    traces = []
    for brain in ("ffnn", "grnn", "lrnn"):
        pr = env_problem(env, brain, seed=seed)
        g = certificates_for(brain, pr.landmarks, pr.world.n_inputs)["pose memory"]
        assert np.all(g >= pr.layout.low) and np.all(g <= pr.layout.high)
        traces.append([pr.trace(g, int(t)) for t in ts])
    for other in traces[1:]:
        for a, b in zip(traces[0], other):
            for key in ("pose", "hidden", "outputs", "reward", "visit"):  # bit for bit
                assert np.array_equal(a[key], b[key]), key
    assert np.mean([t["fitness"] for t in traces[0]]) > (0 if env == "2tactile" else 5)


def test_the_other_handedness_is_the_exact_mirror_of_the_stored_weights():
    from evobrains.brains import ffnn
    from evobrains.experiments.capi_doya_2005.certificates import (
        FFNN_W_HO,
        FFNN_W_IH,
        ffnn_certificate,
    )
    from evobrains.experiments.capi_doya_2005.pose_memory import mirror_weights

    lay = ffnn.layout(7, 2)
    m_ih, m_ho = mirror_weights(FFNN_W_IH, FFNN_W_HO)
    g = ffnn_certificate(1)
    assert np.array_equal(g[lay.slice("w_ih")], m_ih.ravel())  # nothing clipped
    assert np.array_equal(g[lay.slice("w_ho")], m_ho.ravel())
    assert np.array_equal(ffnn_certificate(-1)[lay.slice("w_ih")], FFNN_W_IH.ravel())


def test_the_best_construction_is_chosen_on_the_episodes_given():
    from evobrains.experiments.capi_doya_2005.certificates import certificates_for
    from evobrains.experiments.capi_doya_2005.levels import _best_construction
    from evobrains.seeding import tuning_seeds

    pr = problem_for("foraging-grnn-fixed", seed=0)
    c = certificates_for("grnn", pr.landmarks)
    idle = np.zeros_like(c["own"])  # all weights 0: both wheels at 0.5, straight on
    name, g = _best_construction(pr, {"idle": idle, **c}, tuning_seeds(0, 4))
    assert name == "pose memory" and g is c["pose memory"]  # 19 against 14.9 on layout 0
    name, _ = _best_construction(pr, {"a": c["own"], "b": c["own"].copy()}, tuning_seeds(0, 2))
    assert name == "a"  # a tie keeps the first


def test_a_construction_outside_the_bounds_is_refused_not_clipped():
    from evobrains.experiments.capi_doya_2005.certificates import embed_ffnn, ffnn_certificate

    g = ffnn_certificate(-1).copy()
    g[0] = 11.0  # past the weights' bound: clipped, it would be another controller
    with pytest.raises(
        ValueError, match=r"embed_ffnn into grnn: gene 0 is 11; allowed: \[-10, 10\]"
    ):
        embed_ffnn(g, "grnn")


def _memory_run(genome, n_inputs, xs):
    """The decoded LRNN's memory states after each input vector of ``xs`` (reference step)."""
    from evobrains.brains import lrnn
    from evobrains.worlds.foraging.reference import brain_step

    net = lrnn.decode(genome, lrnn.layout(n_inputs, 2))
    m, out = list(net["m0"]), []
    for x in xs:
        _, _, m = brain_step(net, list(x), [0.0] * net["n_hidden"], m)
        out.append(tuple(int(v) for v in m))
    return out


def test_two_tactile_lrnn_knows_the_nest_by_its_sight_step_by_step():
    """to_nest (unit 2) and seen_nest (4) by hand: set by a food or water pulse, the nest
    seen, lost from view: the phase ends; the nest in view alone never starts one."""
    from evobrains.experiments.capi_doya_2005.certificates import lrnn_certificate

    def x(colour=None, tf=0.0, tw=0.0):  # angle, R, G, B, T_food, T_water
        return [0.5, float(colour == "R"), float(colour == "G"), float(colour == "B"), tf, tw]

    steps = [x("G"), x(), x("R"), x("R", tf=1), x(), x("B"), x("G"), x("G"), x(),
             x("G"), x("B", tw=1), x("G"), x()]  # fmt: skip
    m = _memory_run(lrnn_certificate(6), 6, steps)
    to_nest = [s[2] for s in m]
    seen = [s[4] for s in m]
    last_food = [s[3] for s in m]
    assert all(s[0] == 1 and s[1] == 1 for s in m)  # the two bias units
    assert to_nest == [0, 0, 0, 1, 1, 1, 1, 1, 0, 0, 1, 1, 0]
    assert seen[:3] == [1, 1, 1]  # seen before any visit: harmless while to_nest is off
    assert seen[3:] == [0, 0, 0, 1, 1, 1, 1, 0, 1, 1]  # reset by each pulse
    assert last_food == [0, 0, 0, 1, 1, 1, 1, 1, 1, 1, 0, 0, 0]


def test_two_tactile_lrnn_ends_its_nest_phase_at_the_nest():
    """In traced episodes (compiled kernel) to_nest goes off within 15 steps of an
    in-order nest visit (about 8, the robot crossing it) far more often than anywhere else."""
    from evobrains.experiments.capi_doya_2005.certificates import lrnn_certificate
    from evobrains.worlds.foraging.physics import NEST

    pr = env_problem("2tactile", "lrnn", seed=2)
    g = lrnn_certificate(6)
    at_nest = offs = 0
    for t in held_out_seeds(2, 4):
        tr = pr.trace(g, int(t))
        n = tr["memory"][:, 2]
        off = np.flatnonzero((n[:-1] == 1) & (n[1:] == 0)) + 1
        nest = np.flatnonzero((tr["visit"] == NEST) & (tr["goal"] == NEST))  # in order
        offs += off.size
        at_nest += sum(np.any((off > v) & (off <= v + 15)) for v in nest)
    assert offs > 20 and at_nest >= 0.9 * offs, (at_nest, offs)  # measured: 29 of 29


def test_two_tactile_constructions_are_the_lrnn_own_and_the_pose_memory_without_t_nest():
    from evobrains.brains import ffnn
    from evobrains.experiments.capi_doya_2005.certificates import (
        FFNN_W_IH,
        certificates_for,
        ffnn_certificate,
    )

    pr = env_problem("2tactile", "grnn", seed=0)
    assert pr.world.n_inputs == 6
    assert list(certificates_for("grnn", pr.landmarks, 6)) == ["pose memory"]
    assert list(certificates_for("ffnn", pr.landmarks, 6)) == ["pose memory"]
    assert list(certificates_for("lrnn", pr.landmarks, 6)) == ["own", "pose memory"]
    w = ffnn_certificate(-1, 6)[ffnn.layout(6, 2).slice("w_ih")]
    assert np.array_equal(w, FFNN_W_IH[:6].ravel())  # the 3-tactile rules, T_nest's row gone
    with pytest.raises(ValueError, match="brain: got 'grnn' with 2 tactile units"):
        certificate_for("grnn", pr.landmarks, 6)


def test_each_environments_problem_is_its_arms():
    """The levels build each environment's problem as the paper reproduction's arm does
    (levels cannot import the driver, so the two spellings are held equal here)."""
    from evobrains.config import load_config
    from evobrains.experiments.capi_doya_2005.driver import ARMS
    from evobrains.tasks import build_problem

    for arm in ARMS:
        want = build_problem(load_config(arm.preset, arm.overrides, seed=3).problem_spec())
        got = env_problem(arm.environment, arm.brain, seed=3)
        assert got.world == want.world and got.brain_params == want.brain_params, arm.id
        assert np.array_equal(got.landmarks, want.landmarks) and got.layout.size == want.layout.size


@pytest.mark.parametrize("env,n_inputs", [("changing", 7), ("2tactile", 6)])
def test_the_memory_claims_reading_passes_on_a_memory_built_to_hold_the_goal(env, n_inputs):
    """The memory-encodes-goal rule (claims.py: median accuracy >= 0.8 and >= 0.2 over the
    baseline) can pass: the LRNN certificate's flip-flops name the next target by
    construction (measured on layouts 0-9, 20 test episodes: 1.00 changing and fixed, 0.83-0.97
    with 2 tactile units, where to_nest goes off some steps after the nest visit)."""
    from evobrains.experiments.capi_doya_2005.certificates import lrnn_certificate
    from evobrains.experiments.capi_doya_2005.state_codes import memory_code_accuracy, seq_pos

    pr = env_problem(env, "lrnn", seed=0)
    traces = pr.traces(lrnn_certificate(n_inputs), held_out_seeds(0, 6))
    for tr in traces:
        tr["seq_pos"] = seq_pos(tr)
    goal = memory_code_accuracy(traces)
    assert goal["accuracy"] >= 0.9 and goal["accuracy"] - goal["baseline"] >= 0.4, goal
    assert memory_code_accuracy(traces, key="phase")["accuracy"] >= 0.9
