"""One writer per directory: a second writer fails at once; a killed holder leaves no lock."""

import os
import signal
import subprocess
import sys
import time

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
