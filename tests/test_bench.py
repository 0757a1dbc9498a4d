"""The benchmark's parts: the plain baseline computes the kernel's episodes, the CPU is named."""

import numpy as np

from evobrains.bench.foraging import plain_rollout
from evobrains.bench.machine import cpu_info
from evobrains.brains import PACKED_BRAINS, BrainParams
from evobrains.worlds.foraging import ForagingParams, ForagingProblem

CPUINFO = """processor\t: 0
vendor_id\t: AuthenticAMD
cpu family\t: 23
model\t\t: 1
model name\t: AMD EPYC 7551 32-Core Processor
stepping\t: 2
flags\t\t: fpu sse sse4_2 avx avx2 fma

processor\t: 1
model name\t: another
"""


def test_cpu_info_reads_the_first_processor():
    info = cpu_info(CPUINFO)
    assert info["model"] == "AMD EPYC 7551 32-Core Processor"
    assert info["vendor"] == "AuthenticAMD" and info["family_model_stepping"] == "23/1/2"
    assert info["simd"] == ["sse4_2", "avx", "avx2", "fma"] and info["vector_bits"] == 256
    assert cpu_info(CPUINFO.replace("fma", "fma avx512f"))["vector_bits"] == 512
    assert cpu_info("")["model"]  # no /proc/cpuinfo: the platform's name


def test_plain_baseline_runs_the_kernels_episodes():
    """Same start, noise, sensing, brain, substeps and visit rules: the fitness agrees with
    the kernel's but for episodes where libm's last ulp tips a threshold."""
    world = ForagingParams(environment="changing", lifetime=10.0)
    for name in PACKED_BRAINS:
        pr = ForagingProblem(world, BrainParams(name=name), 0)
        g = pr.layout.random(np.random.default_rng(1), 64)
        seeds = np.arange(64, dtype=np.uint64)
        pk = pr.packing
        packed = np.ascontiguousarray(pr.brain.pack(g, pr.layout, pk))
        plain = plain_rollout(packed, seeds, pr.landmarks, pr.consts, pk.offsets,
                              (pk.n_in, pk.n_out, pk.H, pk.M), pr.brain.USES_CONTEXT,
                              pr.brain.USES_MEMORY)  # fmt: skip
        kernel = pr.evaluate(g, seeds[:, None])[:, 0]
        assert np.abs(kernel).sum() > 0
        assert np.mean(plain == kernel) >= 0.95, name


def test_search_throughput_splits_the_time_outside_the_kernel():
    """The paper GA's quick search: its own rollout calls are timed, and the three shares
    (in one batch, the batches' extra, outside the calls) add up to the wall time."""
    from evobrains.bench import search
    from evobrains.worlds.foraging import problem

    inner = problem.rollout
    r = search.measure("paper_ga", quick=True)
    assert problem.rollout is inner  # the timing wrapper is gone again
    assert 0.0 < r["kernel_calls_s"] < r["wall_s"]
    assert r["episodes"] == r["evaluations"] * r["episodes_per_evaluation"]
    kernel_s = r["episodes"] / r["kernel_episodes_per_s"]
    if r["kernel_calls_s"] >= kernel_s:  # the usual case: small batches cost more
        total = kernel_s / r["wall_s"] + r["small_batch_cost"] + r["outside_kernel_calls"]
        assert abs(total - 1.0) < 1e-9
    # the split never loses part of the overhead (equal when the batches cost at least one)
    assert r["outside_kernel_calls"] + r["small_batch_cost"] >= r["overhead"] - 1e-9
    per_gen = 1e3 * r["wall_s"] * r["outside_kernel_calls"] / r["generations"]
    assert abs(r["outside_ms_per_generation"] - per_gen) < 1e-9 * max(1.0, per_gen)
    assert set(r["cycle_ms"]) == {"compiled", "python"}
    assert all(v > 0 for v in r["cycle_ms"].values())
