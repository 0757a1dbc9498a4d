"""Capacity certificates: in bounds, scoring what they promise through the compiled kernel,
and the same episodes by the reference twin."""

import numpy as np
import pytest

from evobrains.experiments.capi_doya_2005.certificates import CERTIFICATES
from evobrains.interop import problem_for
from evobrains.seeding import held_out_seeds

# (brain, environment) -> least mean fitness and nest alternation over layouts 1-3 x 20
# held-out episodes; measured: lrnn 17.0 / 1.00 (both), grnn 14.9 fixed, 13.6 changing, 0.99
FLOORS = {
    ("lrnn", "changing"): (15.0, 0.95),
    ("lrnn", "fixed"): (15.0, 0.95),
    ("grnn", "changing"): (11.5, 0.9),
    ("grnn", "fixed"): (12.5, 0.9),
}


@pytest.mark.parametrize("brain,env", sorted(FLOORS))
def test_certificate_scores(brain, env):
    g = CERTIFICATES[brain]()
    fits, alts = [], []
    for seed in (1, 2, 3):
        pr = problem_for(f"foraging-{brain}-{env}", seed=seed)
        assert np.all(g >= pr.layout.low) and np.all(g <= pr.layout.high)
        ts = held_out_seeds(seed, 20)
        f, counts = pr.evaluate_visits(np.repeat(g[None], 20, axis=0), ts[:, None])
        fits.append(f.mean())
        c = counts.sum(axis=(0, 1))
        alts.append(c[3] / c[2])
    lo_fit, lo_alt = FLOORS[(brain, env)]
    assert np.mean(fits) >= lo_fit and np.mean(alts) >= lo_alt, (fits, alts)


@pytest.mark.parametrize("brain", sorted(CERTIFICATES))
def test_certificate_matches_reference_twin(brain):
    g = CERTIFICATES[brain]()
    pr = problem_for(f"foraging-{brain}-changing", seed=1)
    seed = int(held_out_seeds(1, 1)[0])
    fast = pr.trace(g, seed)
    ref = pr.reference_trace(g, seed)
    assert fast["fitness"] == ref["fitness"] and fast["fitness"] > 5
    assert np.array_equal(fast["visit"], ref["visit"])
