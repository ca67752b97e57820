"""The flight's worker for reach-ahead's cycles ends with its swarm: jobs not started are
cancelled, the thread ends after the one it is making, and nothing is taken after close."""

from __future__ import annotations

import threading

import pytest

from swarmctl.control.cycle_jobs import ThreadJobs


def test_jobs_run_in_order_and_close_cancels_the_rest_and_ends_the_thread() -> None:
    jobs = ThreadJobs()
    started, release = threading.Event(), threading.Event()

    def slow() -> str:
        started.set()
        release.wait(10)
        return "made"

    first = jobs.submit(slow)
    assert started.wait(10)
    queued = [jobs.submit(lambda i=i: i) for i in range(3)]
    jobs.close()
    release.set()
    assert first.result(timeout=10) == "made"  # the one being made is finished
    thread = jobs._thread
    assert thread is not None
    thread.join(10)
    assert not thread.is_alive()
    assert all(q.cancelled() for q in queued)
    late = jobs.submit(lambda: 1)
    assert late.cancelled()


def test_an_error_reaches_whoever_asks_for_the_result() -> None:
    jobs = ThreadJobs()

    def broken() -> None:
        raise ValueError("no cycle")

    job = jobs.submit(broken)
    with pytest.raises(ValueError, match="no cycle"):
        job.result(timeout=10)
    assert jobs.submit(lambda: 2).result(timeout=10) == 2
    jobs.close()


def test_the_process_exit_waits_for_the_cycle_being_made(tmp_path) -> None:  # type: ignore[no-untyped-def]
    """A swarm never closed (a run refused before its flight): at exit the runner is closed and
    its cycle finished, so the interpreter never stops the thread in the middle of C++ (HiGHS
    aborted the process, exit 134, when it did). The job here marks its end in a file."""
    import subprocess
    import sys

    done = tmp_path / "done"
    code = ("import threading, time\n"
            "from swarmctl.control.cycle_jobs import ThreadJobs\n"
            "jobs, started = ThreadJobs(), threading.Event()\n"
            "def cycle():\n"
            "    started.set(); time.sleep(1.0)\n"
            f"    open({str(done)!r}, 'w').write('made')\n"
            "jobs.submit(cycle); jobs.submit(lambda: 1 / 0)\n"
            "started.wait(10)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60, check=False)
    assert out.returncode == 0, out.stderr
    assert done.read_text() == "made"  # a daemon thread alone would have been dropped before this
