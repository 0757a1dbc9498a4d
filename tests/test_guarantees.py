"""What a kill, a second writer and a refused write leave behind (docs/guarantees.md).

Kills are SIGKILLs of the real command, at random moments and at chosen points (a checkpoint
written but not yet renamed, half a metrics row, the report half done: ``fault_cli.py``);
every resume must give the result of the uninterrupted run or reproduction.
"""

import errno
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from conftest import kill_after_rows
from evobrains.cli import main
from evobrains.config import load_config
from evobrains.experiments import reproduce as repro
from evobrains.params import ConfigError
from evobrains.runs import atomic, load_checkpoint, resume_run, run_experiment
from evobrains.runs.atomic import EXIT_WRITE_FAILED, WriteFailed
from evobrains.runs.lock import DirectoryLocked
from test_lock import HOLD

HERE = Path(__file__).resolve().parent
RUN = [
    "generations=300",
    "population=30",
    "checkpoint_every=5",
    "checkpoint_min_s=0",
    "function.noise_sd=0.3",
]
RUN += ["evaluation.episodes=2"]


def run_args(*extra, seed=4):
    sets = [a for kv in [*RUN, *extra] for a in ("--set", kv)]
    return ["run", "rastrigin-10", "--seed", str(seed), "--quiet", "--no-report", *sets]


def run_config(*extra, seed=4):
    return load_config("rastrigin-10", [*RUN, *extra], seed=seed)


def metrics_without_wall(path):
    lines = (Path(path) / "metrics.csv").read_text().splitlines()
    return [",".join(line.split(",")[:-1]) for line in lines]


def same_run(a, b):
    assert metrics_without_wall(a) == metrics_without_wall(b)
    assert json.loads((Path(a) / "best.json").read_text()) == json.loads(
        (Path(b) / "best.json").read_text()
    )


def same_reproduction(a, b):
    for name in ("claims.json", "remeasured.json"):
        assert json.loads((a / name).read_text()) == json.loads((b / name).read_text()), name
    runs = sorted(p.name for p in (a / "runs").iterdir())
    assert runs == sorted(p.name for p in (b / "runs").iterdir())
    for r in runs:
        same_run(a / "runs" / r, b / "runs" / r)


# -- the command under a pause point, and kills ---------------------------------------------


def start(point, *args):
    cmd = [sys.executable, str(HERE / "fault_cli.py"), point, "--", *args]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def finish(point, *args):
    p = start(point, *args)
    out, err = p.communicate(timeout=300)
    assert p.returncode == 0, err
    return out


def kill_when_paused(proc):
    """SIGKILL at the pause point; False if the command ended before reaching it."""
    line = proc.stdout.readline()
    if line.strip() != "PAUSED":
        proc.wait(timeout=300)
        return False
    proc.kill()
    proc.wait()
    return True


POINTS = ["rename:state.npz:{k}", "append:{k}", "rename:best.json:1", "time"]


def kill_once(rng, point, args, root, rows_total):
    """Start ``args`` and kill it at ``point`` (a random N); True if it was killed."""
    k = int(rng.integers(1, 9))  # soon enough that a resume of the rest still gets there
    if point == "time":
        rows = int(rng.integers(1, rows_total // 3))
        return kill_after_rows(start("none", *args), root, rows)
    return kill_when_paused(start(point.format(k=k), *args))


# -- one writer -------------------------------------------------------------------------------


def test_two_resumes_of_a_killed_run_one_writer(tmp_path):
    extra = ("generations=1000",)
    ref = run_experiment(run_config(*extra), tmp_path / "ref", progress="quiet").run_dir
    run = tmp_path / "r"
    assert kill_after_rows(start("none", *run_args(*extra), "--out", str(run)), run, 60)
    cmd = [sys.executable, "-m", "evobrains.cli", "resume", str(run), "--quiet"]
    both = [subprocess.Popen(cmd, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    t0 = time.perf_counter()
    ends = [(p.wait(timeout=300), p.stderr.read(), time.perf_counter() - t0) for p in both]
    codes = sorted(code for code, _, _ in ends)
    assert codes == [0, 2], ends
    code, err, took = next(e for e in ends if e[0] == 2)
    assert err.count("\n") == 1 and "Traceback" not in err
    assert f"run directory {str(run)!r}: in use by process " in err
    assert f"resume {run}" in err  # the holder's command line
    assert took < 30  # at once, not after the other's run
    same_run(ref, run)


@pytest.fixture
def held(tmp_path):
    """A directory locked by another process, for as long as the test runs."""

    def hold(path):
        p = subprocess.Popen([sys.executable, "-c", HOLD, str(path)], stdout=subprocess.PIPE)
        procs.append(p)
        assert p.stdout.readline().strip() == b"held"
        return p

    procs = []
    yield hold
    for p in procs:
        p.kill()
        p.wait()


def test_a_second_writer_changes_nothing(tmp_path, held, capsys):
    run = tmp_path / "r"
    run_experiment(run_config("generations=20"), run, progress="quiet")
    before = {p: p.read_bytes() for p in run.rglob("*") if p.is_file() and p.name != ".lock"}
    holder = held(run)
    with pytest.raises(DirectoryLocked, match=f"in use by process {holder.pid} "):
        resume_run(run, progress="quiet")
    assert main(["report", str(run)]) == 2  # a report writes: it waits for no one, it fails
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "in use by process" in err
    after = {p: p.read_bytes() for p in run.rglob("*") if p.is_file() and p.name != ".lock"}
    assert before == after
    assert json.loads((run / "best.json").read_text())  # readers are not blocked
    # a reproduction directory: the same
    q = tmp_path / "q"
    held(q)
    with pytest.raises(DirectoryLocked, match="reproduction directory"):
        repro.reproduce("zhang-transport", q, seeds=1, quick=True, progress=False)
    assert [p.name for p in q.iterdir()] == [".lock"]


# -- kills -------------------------------------------------------------------------------------


def test_kills_at_chosen_and_random_points_resume_to_the_same_run(tmp_path):
    rng = np.random.default_rng(16)
    ref = run_experiment(run_config(), tmp_path / "ref", progress="quiet").run_dir
    run = tmp_path / "r"
    args = [*run_args(), "--out", str(run)]
    killed = kill_once(rng, "time", args, run, 300)
    for point in ("rename:state.npz:{k}", "append:{k}"):  # each kill hits a resume
        killed += kill_once(rng, point, ["resume", str(run), "--quiet"], run, 300)
    assert killed == 3
    finish("none", "resume", str(run), "--quiet")
    same_run(ref, run)


@pytest.fixture(scope="module")
def toy_reference(tmp_path_factory):
    mp = pytest.MonkeyPatch()
    mp.syspath_prepend(str(HERE))
    mp.setitem(repro.REPRODUCERS, "toy", "toy_paper")
    out = tmp_path_factory.mktemp("toy") / "ref"
    repro.reproduce("toy", out, quick=True, progress=False)
    yield out
    mp.undo()


def test_killed_reproduction_resumes_to_the_same_claims(tmp_path, toy_reference):
    q = tmp_path / "q"
    rng = np.random.default_rng(5)
    args = ["reproduce", "toy", "--quick", "--quiet", "--out", str(q)]
    assert kill_after_rows(start("none", *args), q, int(rng.integers(20, 100)))
    recorded = json.loads((q / "arguments.json").read_text())
    assert recorded["paper"] == "toy" and recorded["seeds"] == 2 and recorded["arms"] is None
    # the resume is killed in the report, the report.html written but not renamed
    assert kill_when_paused(start("rename:report.html:1", "resume", str(q), "--quiet"))
    assert (q / "claims.json").is_file() and not (q / "report.html").exists()
    out = finish("none", "resume", str(q))
    assert "/1 claims hold" in out
    same_reproduction(toy_reference, q)


def test_reproduce_into_the_same_reproduction_continues_it(tmp_path, toy_reference, monkeypatch):
    monkeypatch.syspath_prepend(str(HERE))
    monkeypatch.setitem(repro.REPRODUCERS, "toy", "toy_paper")
    q = tmp_path / "q"
    repro.reproduce("toy", q, quick=True, progress=False)
    for name in ("best.json", "run.json", "checkpoint/state.npz"):
        (q / "runs" / "noisy-seed1" / name).unlink()  # as if killed before its first checkpoint
    (q / "claims.json").unlink()
    stamp = (q / "runs" / "plain-seed0" / "metrics.csv").stat().st_mtime_ns
    repro.reproduce("toy", q, quick=True, progress=False)  # the same arguments: continued
    assert (q / "runs" / "plain-seed0" / "metrics.csv").stat().st_mtime_ns == stamp  # kept
    same_reproduction(toy_reference, q)
    with pytest.raises(ConfigError, match="holds another reproduction .*evobrains resume"):
        repro.reproduce("toy", q, quick=True, seeds=3, progress=False)
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("mine")
    with pytest.raises(ConfigError, match="allowed: a new or empty directory"):
        repro.reproduce("toy", tmp_path / "other", quick=True, progress=False)
    assert not (tmp_path / "other" / ".lock").exists()  # nothing written into it
    # arguments the driver refuses are not recorded: the same folder takes the right ones
    with pytest.raises(ConfigError, match="--backend: got 'ray'"):
        repro.reproduce("zhang-arm", tmp_path / "arm", backend="ray", progress=False)
    assert not (tmp_path / "arm" / "arguments.json").exists()


def test_the_default_variant_is_recorded_by_name():
    mod = repro.driver("capi-doya-2005")
    default = repro._what(mod, "capi-doya-2005", None, 0, True, None, None)
    assert default == repro._what(mod, "capi-doya-2005", 2, 0, True, "paper", None)
    assert default["variant"] == "paper" and default["seeds"] == 2 and default["arms"] is None


# -- refused writes ---------------------------------------------------------------------------


class _FailingOs:
    """``os`` for evobrains.runs.atomic, refusing the n-th write or fsync of one file."""

    def __init__(self, name, nth, code):
        self.name, self.nth, self.code, self.seen = name, nth, code, 0

    def __getattr__(self, attr):
        return getattr(os, attr)

    def _check(self, fd):
        target = Path(os.readlink(f"/proc/self/fd/{fd}")).name
        if target == self.name or target.startswith(f".tmp-{self.name}-"):
            self.seen += 1
            if self.seen == self.nth:
                raise OSError(self.code, os.strerror(self.code))

    def fsync(self, fd):
        self._check(fd)
        os.fsync(fd)

    def write(self, fd, data):
        self._check(fd)
        return os.write(fd, data)


@pytest.mark.skipif(not Path("/proc/self/fd").is_dir(), reason="needs /proc/self/fd (Linux)")
@pytest.mark.parametrize(
    "name, nth, code",
    [
        ("state.npz", 3, errno.ENOSPC),  # a checkpoint
        ("metrics.csv", 17, errno.EDQUOT),  # a metrics row (append)
        ("best.json", 1, errno.EROFS),
        ("state.npz", 1, errno.EACCES),
    ],
)
def test_a_refused_write_stops_the_run_with_one_line_and_it_resumes(
    tmp_path, monkeypatch, capsys, name, nth, code
):
    extra = ("generations=40",)
    ref = run_experiment(run_config(*extra), tmp_path / "ref", progress="quiet").run_dir
    run = tmp_path / "r"
    monkeypatch.setattr(atomic, "os", _FailingOs(name, nth, code))
    assert main([*run_args(*extra), "--out", str(run)]) == EXIT_WRITE_FAILED
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert f"cannot write {run}" in err and f"{os.strerror(code)} ({errno.errorcode[code]})" in err
    assert f"evobrains resume {run}" in err
    monkeypatch.undo()
    assert not (run / "best.json").exists()
    if (run / "checkpoint" / "state.npz").exists():
        load_checkpoint(run / "checkpoint" / "state.npz")  # the last one is whole
    assert not list(run.rglob(".tmp-*"))  # the refused temp file is gone
    assert main(["resume", str(run), "--quiet"]) == 0  # the space is back
    same_run(ref, run)


def test_a_refused_report_write_is_one_line(tmp_path, monkeypatch, capsys):
    run = tmp_path / "r"
    run_experiment(run_config("generations=10"), run, progress="quiet")
    monkeypatch.setattr(atomic, "os", _FailingOs("report.html", 1, errno.ENOSPC))
    assert main(["report", str(run)]) == EXIT_WRITE_FAILED
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and f"evobrains report {run}" in err
    assert "report.html" in err and "No space left on device (ENOSPC)" in err


def _mount_tmpfs(path, size):
    if sys.platform != "linux" or os.geteuid() != 0:
        pytest.skip("a small tmpfs needs root on Linux (mount -t tmpfs)")
    path.mkdir()
    r = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)], capture_output=True
    )
    if r.returncode != 0:
        pytest.skip(f"mount -t tmpfs refused here: {r.stderr.decode().strip()}")


def _remount(path, opts):
    subprocess.run(["mount", "-o", f"remount,{opts}", str(path)], check=True)


def test_a_full_disk_and_a_read_only_one(tmp_path):
    disk = tmp_path / "disk"
    _mount_tmpfs(disk, "32k")
    try:
        extra = ("generations=600",)  # metrics.csv alone outgrows the disk
        ref = run_experiment(run_config(*extra), tmp_path / "ref", progress="quiet").run_dir
        run = disk / "r"
        with pytest.raises(WriteFailed, match=r"No space left on device \(ENOSPC\)") as e:
            run_experiment(run_config(*extra), run, progress="quiet")
        assert "\n" not in str(e.value) and f"evobrains resume {run}" in str(e.value)
        load_checkpoint(run / "checkpoint" / "state.npz")
        _remount(disk, "ro")
        with pytest.raises(WriteFailed, match=r"Read-only file system \(EROFS\)"):
            resume_run(run, progress="quiet")
        _remount(disk, "rw,size=4m")
        resume_run(run, progress="quiet")
        same_run(ref, run)
    finally:
        subprocess.run(["umount", "-l", str(disk)], check=False)


# -- the full loop (slow) ---------------------------------------------------------------------


@pytest.mark.slow
def test_many_kills(tmp_path, toy_reference):
    """Runs and reproductions, each killed 1-3 times at random points, 24 scenarios."""
    rng, scenarios = np.random.default_rng(2026), 24
    refs = {
        s: run_experiment(run_config(seed=s), tmp_path / f"ref{s}", progress="quiet").run_dir
        for s in (1, 2)
    }
    report_points = ["rename:claims.json:1", "rename:remeasured.json:1", "rename:*.png:1"]
    kills = 0
    for i in range(scenarios):
        out = tmp_path / f"s{i}"
        if i % 2 == 0:
            seed = int(rng.integers(1, 3))
            first = [*run_args(seed=seed), "--out", str(out)]
            points, rows = POINTS, 300
        else:
            first = ["reproduce", "toy", "--quick", "--quiet", "--out", str(out)]
            points, rows = [*POINTS, *report_points], 120
        args = first
        for _ in range(int(rng.integers(1, 4))):
            point = points[int(rng.integers(len(points)))]
            kills += kill_once(rng, point, args, out, rows)
            resumable = (out / "config.toml").is_file() or (out / "arguments.json").is_file()
            args = ["resume", str(out), "--quiet"] if resumable else first
        finish("none", *args)
        if i % 2 == 0:
            same_run(refs[seed], out)
        else:
            same_reproduction(toy_reference, out)
    print(f"{kills} kills in {scenarios} scenarios, every resume identical")
    assert kills >= scenarios
