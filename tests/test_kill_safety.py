"""A reproduction's driver SIGKILLed at random moments leaves nothing behind (docs/guarantees.md).

The real command (``evobrains reproduce PAPER --quick``) runs in its own process group and is
killed while its pool of worker processes starts, in the middle of its runs, or while it
builds its report (figures drawn in forked workers). After each kill, within 5 s no process
of its group is left (a worker that outlived it would hold the reproduction's ``.lock``, and
``evobrains resume`` would be refused for as long as it idled), then ``evobrains resume`` takes
the directory over at once, saying so in one line, and is itself killed at the next moment;
the last resume ends, and its results (``claims.json``, ``remeasured.json`` or the driver's
measurements, every run's metrics and best genome) equal those of a reproduction never
killed. The moments are drawn by seeded generators, one per test.
"""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import kill_after_rows
from evobrains.runs.lock import lock_holder
from test_guarantees import metrics_without_wall

pytestmark = pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads /proc")

CLI = [sys.executable, "-m", "evobrains.cli"]
GONE_WITHIN_S = 5.0
RAY_GONE_S = 120.0  # the raylet's children wait out Ray's GCS reconnect timeout (60 s) first
# what a reproduction measures, whichever of these its driver writes
MEASURED = ("claims.json", "remeasured.json", "results.json", "measurements.json")
# a run's numbers that do not depend on timing
RUN_FILES = ("best.json", "result.json", "examples.csv")
SMALL_CAPI = ["--seeds", "1", "--arms", "changing-ffnn,changing-lrnn"]


# -- processes, from /proc ------------------------------------------------------------------


def _table():
    """{pid: (parent, process group, start time)} of the live (not zombie) processes."""
    out = {}
    for proc in Path("/proc").glob("[0-9]*"):
        try:
            fields = (proc / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if fields[0] != "Z":
            out[int(proc.name)] = (int(fields[1]), int(fields[2]), int(fields[19]))
    return out


def _children(pid):
    return [p for p, (parent, _, _) in _table().items() if parent == pid]


def _descendants(pid, table):
    """``pid``'s descendants in ``table``, as (pid, start time) (a pid may be reused)."""
    out, todo = set(), [pid]
    while todo:
        parent = todo.pop()
        for p, (pp, _, start) in table.items():
            if pp == parent and (p, start) not in out:
                out.add((p, start))
                todo.append(p)
    return out


def _forked(pid):
    """``pid``'s children that are forks of it (the same command line; a spawned worker or
    multiprocessing's resource tracker runs ``python -c ...``)."""
    return [c for c in _children(pid) if _command(c) == _command(pid)]


def _command(pid):
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode()[:160]
    except OSError:
        return "?"


def assert_all_gone(pgid, seen=(), within_s=GONE_WITHIN_S):
    """No live process of group ``pgid`` (None: no group) and none of ``seen`` (pid, start
    time), within ``within_s`` seconds."""
    deadline = time.monotonic() + within_s
    while True:
        table = _table()
        left = {p for p, (_, g, _) in table.items() if g == pgid and pgid is not None}
        left |= {p for p, start in seen if p in table and table[p][2] == start}
        if not left or time.monotonic() > deadline:
            break
        time.sleep(0.05)
    assert not left, f"left {within_s} s after the kill: " + "; ".join(
        f"{p} {_command(p)}" for p in sorted(left)
    )


# -- a reproduction, run and killed ---------------------------------------------------------


def _count(root, name, count):
    """``count(path)`` summed over the files called ``name`` below ``root`` (one that is
    being replaced, or half written, counts 0)."""
    total = 0
    for path in Path(root).rglob(name):
        try:
            total += count(path)
        except (OSError, ValueError):
            pass
    return total


def _finished_runs(root):
    return _count(root, "run.json", lambda p: json.loads(p.read_text()).get("status") == "finished")


def _rows(root):
    return _count(root, "metrics.csv", lambda p: len(p.read_text().splitlines()) - 1)


class Command:
    """``evobrains ARGS`` in a process group of its own, its stderr in a file."""

    def __init__(self, args, out, log):
        self.out, self.log = Path(out), Path(log)
        with open(self.log, "w") as err:
            self.proc = subprocess.Popen(
                [*CLI, *args], stdout=subprocess.DEVNULL, stderr=err, process_group=0
            )
        self.pid = self.proc.pid
        self.seen = set()  # (pid, start time) of every descendant seen while it ran

    def err(self):
        return self.log.read_text()

    def wait_until(self, ready, timeout_s=900):
        """Poll ``ready()`` while the command runs; False if it ended first."""
        deadline = time.monotonic() + timeout_s
        while self.proc.poll() is None and time.monotonic() < deadline:
            self.seen |= _descendants(self.pid, _table())
            if ready():
                return True
            time.sleep(0.05)
        return False

    def holds_the_directory(self):
        return (lock_holder(self.out) or {}).get("pid") == self.pid

    def kill(self):
        """SIGKILL the command alone (its workers must go by themselves); True if killed."""
        if self.proc.poll() is not None:
            return False
        self.proc.kill()
        self.proc.wait()
        return True

    def cleanup(self):
        try:
            os.killpg(self.pid, signal.SIGKILL)
        except OSError:
            pass
        if self.proc.poll() is None:
            self.proc.wait()


def reproduce_args(paper, out, extra=()):
    return ["reproduce", paper, "--quick", *extra, "--out", str(out)]


def uninterrupted(paper, out, extra=()):
    """A reproduction never killed: its directory, how many runs and rows it has, and how
    long its report took (from its last run's end)."""
    cmd = Command(reproduce_args(paper, out, extra), out, f"{out}.log")
    seen = [0, time.monotonic()]  # runs finished, and when the last one was

    def count() -> bool:
        n = _finished_runs(out)
        if n > seen[0]:
            seen[:] = [n, time.monotonic()]
        return False

    try:
        cmd.wait_until(count)
        assert cmd.proc.wait() == 0, cmd.err()
        report_s = time.monotonic() - seen[1]
    finally:
        cmd.cleanup()
    return {"dir": Path(out), "runs": _finished_runs(out), "rows": _rows(out), "report_s": report_s}


def kill_at(cmd, moment, ref, rng):
    """Kill ``cmd`` at ``moment`` ('start': while its pool starts; 'mid': after a random
    number of further metrics rows; 'report': at a random time into its report; 'figures':
    while its report's forked figure workers draw); True if it was killed (False: it had
    ended first)."""
    if moment == "start":
        if cmd.wait_until(lambda: _children(cmd.pid) or _rows(cmd.out) >= ref["rows"]):
            time.sleep(float(rng.uniform(0.0, 1.0)))
        return cmd.kill()
    if moment == "mid":
        left = ref["rows"] - _rows(cmd.out)
        if left < 2:
            return kill_at(cmd, "report", ref, rng)
        return kill_after_rows(cmd.proc, cmd.out, _rows(cmd.out) + int(rng.integers(1, left)))
    assert moment in ("report", "figures"), moment
    report = lambda: _finished_runs(cmd.out) >= ref["runs"] and cmd.holds_the_directory()  # noqa: E731
    if moment == "report" and cmd.wait_until(report):
        # a resume's report may take half the first one's: it reuses what that one measured
        time.sleep(float(rng.uniform(0.0, 0.4 * ref["report_s"])))
    if moment == "figures" and cmd.wait_until(lambda: report() and _forked(cmd.pid)):
        time.sleep(float(rng.uniform(0.0, 0.3)))  # while the report's figure workers draw
    return cmd.kill()


def kill_and_resume(paper, out, moments, ref, rng, extra=()):
    """The reproduction started and killed at ``moments``, each kill's resume killed at the
    next one, the last resume run to its end; returns the number of kills."""
    kills, left_by = 0, None  # left_by: the killed command whose lock record is in the file
    args = reproduce_args(paper, out, extra)
    for k, moment in enumerate([*moments, None]):
        cmd = Command(args, out, f"{out}.{k}.log")
        try:
            killed = moment is not None and kill_at(cmd, moment, ref, rng)
            if not killed:
                assert cmd.proc.wait() == 0, cmd.err()
            err, record = cmd.err(), (lock_holder(out) or {}).get("pid")
            assert "in use by" not in err and "Traceback" not in err, err
            if left_by is not None and record != left_by:  # it took that lock over: one line
                note = f"note: took over the lock of {out} from process {left_by}, which no"
                assert note in err, (k, moment, killed, record, err)
            if killed:
                kills += 1
                assert_all_gone(cmd.pid, cmd.seen)
            # the record a next writer finds: the killed command's, or one it had not replaced
            left_by = record if killed and record in (cmd.pid, left_by) else None
        finally:
            cmd.cleanup()  # nothing is left by now, unless a check failed
        if moment is None:
            return kills
        args = ["resume", str(out)]


def _without_wall(data):
    """``data`` (parsed JSON) without its wall times: they are all a resume may change."""
    if isinstance(data, dict):
        return {k: _without_wall(v) for k, v in data.items() if not k.endswith("wall_s")}
    if isinstance(data, list):
        return [_without_wall(v) for v in data]
    return data


def _same_file(got, want):
    if want.suffix == ".json":  # the same, but for wall times
        got, want = (_without_wall(json.loads(p.read_text())) for p in (got, want))
        assert got == want
    else:
        assert got.read_bytes() == want.read_bytes()


def same_results(a, b):
    """The same measurements, and every run's metrics (but wall times) and genomes."""
    a, b = Path(a), Path(b)
    for name in MEASURED:
        if (a / name).exists():
            _same_file(b / name, a / name)
    runs = sorted(p.parent.relative_to(a) for p in a.rglob("run.json"))
    assert runs and runs == sorted(p.parent.relative_to(b) for p in b.rglob("run.json"))
    for r in runs:
        assert metrics_without_wall(a / r) == metrics_without_wall(b / r), r
        for name in RUN_FILES:
            if (a / r / name).exists():
                _same_file(b / r / name, a / r / name)


@pytest.fixture(scope="module")
def references(tmp_path_factory):
    """Uninterrupted reproductions, made once for the module's tests."""
    made = {}

    def get(paper, extra=()):
        key = (paper, tuple(extra))
        if key not in made:
            out = tmp_path_factory.mktemp("reference") / paper
            made[key] = uninterrupted(paper, out, extra)
        return made[key]

    return get


def _trials(references, tmp_path, paper, chains, seed, extra=()):
    ref = references(paper, extra)
    rng = np.random.default_rng(seed)
    kills = 0
    for c, moments in enumerate(chains):
        out = tmp_path / f"{paper}-{c}"
        kills += kill_and_resume(paper, out, moments, ref, rng, extra)
        same_results(ref["dir"], out)
    return kills


# -- the tests ------------------------------------------------------------------------------


@pytest.mark.slow
@pytest.mark.ci
def test_a_killed_reproduction_leaves_no_process_and_resumes(references, tmp_path):
    """CI's share: a small Capi & Doya reproduction (two arms, one seed: a pool of two)
    killed in its pool, then its resume killed while its report's figure workers draw (they
    used to stay behind, holding the lock)."""
    kills = _trials(references, tmp_path, "capi-doya-2005", [["mid", "figures"]], 20, SMALL_CAPI)
    assert kills == 2 if (os.cpu_count() or 1) > 1 else kills >= 1  # one core: drawn here


@pytest.mark.slow
def test_capi_doya_killed_ten_times(references, tmp_path):
    """The full quick reproduction killed 10 times or more in three chains of kills (a
    report may end before its moment comes: eleven moments)."""
    chains = [
        ["start", "mid", "mid", "report"],
        ["mid", "report", "figures", "report"],
        ["start", "mid", "report"],
    ]
    assert _trials(references, tmp_path, "capi-doya-2005", chains, 2005) >= 10


@pytest.mark.slow
@pytest.mark.parametrize("paper", ["zhang-arm", "zhang-transport"])
def test_zhang_reproductions_killed(references, tmp_path, paper):
    assert _trials(references, tmp_path, paper, [["start", "mid", "report"]], 7) >= 2


@pytest.mark.slow
def test_a_killed_ray_driver_leaves_no_ray_process(references, tmp_path):
    """``--backend ray`` with no address: the driver starts its own local cluster. Killed
    while its tasks run: the processes it started itself (GCS, raylet, monitors), which Ray
    binds to it with a parent-death signal, end within 5 s; the resume here takes over at
    once, while the raylet's own children (its two agents, its workers) still wind down, and
    gives the uninterrupted result; and those children end too, within RAY_GONE_S
    (docs/guarantees.md says why they take so long)."""
    pytest.importorskip("ray")
    ref = references("zhang-transport")
    out = tmp_path / "ray"
    args = [*reproduce_args("zhang-transport", out), "--backend", "ray", "--workers", "2"]
    cmd = Command(args, out, f"{out}.log")
    try:
        tasks = lambda: any("_job_task" in _command(p) for p, _ in cmd.seen)  # noqa: E731
        assert cmd.wait_until(tasks, 300), cmd.err()
        cmd.wait_until(lambda: False, float(np.random.default_rng(8).uniform(1.0, 5.0)))
        table = _table()
        services = {(p, table[p][2]) for p in _children(cmd.pid) if p in table}
        assert services and cmd.kill(), cmd.err()
        killed = time.monotonic()
        assert_all_gone(None, services)
        resume = Command(["resume", str(out), "--backend", "local"], out, f"{out}.resume.log")
        try:
            assert resume.proc.wait() == 0, resume.err()
        finally:
            resume.cleanup()
        assert f"from process {cmd.pid}, which no longer runs" in resume.err()
        same_results(ref["dir"], out)
        assert_all_gone(cmd.pid, cmd.seen, within_s=RAY_GONE_S - (time.monotonic() - killed))
    finally:
        cmd.cleanup()
