"""One writer per directory: a second writer fails at once; a killed holder leaves no lock."""

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from evobrains.params import ConfigError
from evobrains.runs.lock import DirectoryLock, DirectoryLocked, lock_holder

HOLD = (
    "import sys, time\n"
    "from evobrains.runs.lock import DirectoryLock\n"
    "with DirectoryLock(sys.argv[1]):\n"
    "    print('held', flush=True)\n"
    "    time.sleep(60)\n"
)


def _holder(path):
    p = subprocess.Popen([sys.executable, "-c", HOLD, str(path)], stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "held"
    return p


def test_second_writer_fails_naming_the_holder(tmp_path):
    p = _holder(tmp_path)
    try:
        with pytest.raises(DirectoryLocked, match=rf"in use by process {p.pid} on ") as e:
            DirectoryLock(tmp_path, what="run directory").acquire()
        assert isinstance(e.value, ConfigError)  # the CLI's one line and exit 2
        assert str(tmp_path) in str(e.value) and "\n" not in str(e.value)
        assert lock_holder(tmp_path)["pid"] == p.pid
    finally:
        p.kill()
        p.wait()


def test_sigkill_leaves_no_stale_lock(tmp_path):
    p = _holder(tmp_path)
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    assert (tmp_path / ".lock").exists()  # the file may stay; the lock does not
    with DirectoryLock(tmp_path) as lock:
        assert lock.held and lock_holder(tmp_path)["pid"] == os.getpid()
    assert lock_holder(tmp_path) is None  # released: the holder's line is cleared


def test_release_lets_the_next_writer_in(tmp_path):
    lock = DirectoryLock(tmp_path).acquire()
    lock.release()
    t0 = time.perf_counter()
    with DirectoryLock(tmp_path):
        pass
    assert time.perf_counter() - t0 < 1.0  # never waits


def test_a_killed_holder_is_taken_over_with_one_line(tmp_path, capsys):
    p = _holder(tmp_path)
    os.kill(p.pid, signal.SIGKILL)
    p.wait()
    with DirectoryLock(tmp_path):
        pass
    err = capsys.readouterr().err
    assert (
        err
        == f"note: took over the lock of {tmp_path} from process {p.pid}, which no longer runs\n"
    )
    with DirectoryLock(tmp_path):  # released: nothing to take over
        pass
    assert capsys.readouterr().err == ""


def _lock_fds(pid, path):
    """The descriptors of process ``pid`` open on ``path/.lock``."""
    target = os.stat(path / ".lock")
    out = []
    for link in Path(f"/proc/{pid}/fd").iterdir():
        try:
            s = link.stat()
        except OSError:
            continue
        if (s.st_dev, s.st_ino) == (target.st_dev, target.st_ino):
            out.append(link.name)
    return out


def _gone(pid, within_s):
    """Whether ``pid`` ends (or is a zombie) within ``within_s`` seconds."""
    deadline = time.time() + within_s
    while True:
        try:
            state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
        except OSError:
            return True
        if state == "Z":
            return True
        if time.time() > deadline:
            return False
        time.sleep(0.05)


FORK_POOL = (
    "import multiprocessing, os, sys, time\n"
    "from concurrent.futures import ProcessPoolExecutor\n"
    "from evobrains.runs.lock import DirectoryLock\n"
    "def work():\n"
    "    time.sleep(0.2)\n"
    "    return os.getpid()\n"
    "if __name__ == '__main__':\n"
    "    with DirectoryLock(sys.argv[1]):\n"
    "        pool = ProcessPoolExecutor(2, mp_context=multiprocessing.get_context('fork'))\n"
    "        jobs = [pool.submit(work) for _ in range(6)]\n"
    "        print(*sorted({j.result() for j in jobs}), flush=True)\n"
    "        time.sleep(60)\n"
)


@pytest.mark.skipif(not Path("/proc/self/fd").is_dir(), reason="reads /proc")
def test_forked_workers_hold_no_lock_and_end_with_their_parent(tmp_path):
    """A fork pool's workers (the report's figures) close their copy of the lock at once and
    end when the writer is killed: the next writer gets in at once, nothing idles on."""
    script = tmp_path / "pool.py"
    script.write_text(FORK_POOL)
    d = tmp_path / "d"
    p = subprocess.Popen([sys.executable, str(script), str(d)], stdout=subprocess.PIPE, text=True)
    workers = [int(w) for w in p.stdout.readline().split()]
    try:
        assert workers and p.pid not in workers
        assert _lock_fds(p.pid, d) and not any(_lock_fds(w, d) for w in workers)
        os.kill(p.pid, signal.SIGKILL)
        p.wait()
        with DirectoryLock(d):  # at once: no worker keeps the lock
            pass
        assert all(_gone(w, within_s=5) for w in workers), "workers outlived their parent"
    finally:
        for pid in [p.pid, *workers]:
            if not _gone(pid, within_s=0):  # cleanup where the test failed
                os.kill(pid, signal.SIGKILL)


FORK_AND_LEAVE = (
    "import os, sys\n"
    "from evobrains.runs.lock import DirectoryLock\n"
    "with DirectoryLock(sys.argv[1]) as lock:\n"
    "    pid = os.fork()\n"
    "    if pid == 0:\n"
    "        assert not lock.held\n"
    "        lock.release()\n"  # the child's release: not the parent's lock
    "        os._exit(0)\n"
    "    os.waitpid(pid, 0)\n"
    "    print('held', flush=True)\n"
    "    sys.stdin.readline()\n"
)


def test_a_forked_child_never_releases_its_parents_lock(tmp_path):
    cmd = [sys.executable, "-c", FORK_AND_LEAVE, str(tmp_path)]
    p = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "held"
        with pytest.raises(DirectoryLocked, match=rf"in use by process {p.pid} on "):
            DirectoryLock(tmp_path).acquire()
        assert lock_holder(tmp_path)["pid"] == p.pid
    finally:
        p.communicate("\n", timeout=30)


HOLD_AND_HAND_ON = (
    "import subprocess, sys, time\n"
    "from evobrains.runs.lock import DirectoryLock\n"
    "with DirectoryLock(sys.argv[1]) as lock:\n"
    "    child = subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(60)'],\n"
    "                             pass_fds=[lock._fd])\n"
    "    print(child.pid, flush=True)\n"
    "    time.sleep(60)\n"
)


@pytest.mark.skipif(not Path("/proc/self/fd").is_dir(), reason="reads /proc")
def test_a_lock_held_on_by_an_orphan_names_the_orphan(tmp_path):
    """A holder killed while a process it handed the lock's descriptor to lives on: the lock
    is still held, and the refusal names the live process, not the dead writer alone."""
    cmd = [sys.executable, "-c", HOLD_AND_HAND_ON, str(tmp_path)]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True)
    child = int(p.stdout.readline())
    try:
        os.kill(p.pid, signal.SIGKILL)
        p.wait()
        with pytest.raises(DirectoryLocked) as e:
            DirectoryLock(tmp_path, what="run directory").acquire()
        msg = str(e.value)
        assert msg.startswith(f"run directory {str(tmp_path)!r}: in use by process {child} (")
        assert f"its writer, process {p.pid} on " in msg and "no longer runs" in msg
        assert "\n" not in msg
    finally:
        os.kill(child, signal.SIGKILL)


BOUND_CHILD = (
    "import os, subprocess, sys, time\n"
    "if sys.argv[1] == 'parent':\n"
    "    child = subprocess.Popen([sys.executable, '-c', sys.argv[2], 'child', sys.argv[3]])\n"
    "    print(child.pid, flush=True)\n"
    "    time.sleep(60)\n"
    "else:\n"
    "    from evobrains.runs.lock import exit_with_parent\n"
    "    by_signal = sys.argv[2] == 'signal'\n"
    "    period = 600 if by_signal else 0.2\n"
    "    exit_with_parent(os.getppid(), death_signal=by_signal, period_s=period)\n"
    "    print('bound', flush=True)\n"
    "    time.sleep(60)\n"
)


@pytest.mark.parametrize("how", ["signal", "watch"])
def test_a_bound_process_ends_with_its_parent(tmp_path, how):
    """Either way alone ends the process when its parent is killed: the kernel's parent-death
    signal (Linux; the watch thread made too slow to matter), or the watch thread (what
    macOS has)."""
    if how == "signal" and not sys.platform.startswith("linux"):
        pytest.skip("a parent-death signal is Linux's")
    cmd = [sys.executable, "-c", BOUND_CHILD, "parent", BOUND_CHILD, how]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, text=True)
    child = int(p.stdout.readline())
    try:
        assert p.stdout.readline().strip() == "bound"  # the child's line, through the pipe
        os.kill(p.pid, signal.SIGKILL)
        p.wait()
        assert _gone(child, within_s=3), f"{how}: the child outlived its parent"
    finally:
        if not _gone(child, within_s=0):
            os.kill(child, signal.SIGKILL)
