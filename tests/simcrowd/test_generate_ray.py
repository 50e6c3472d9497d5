"""``simcrowd generate --backend ray`` on a real local Ray cluster: the files of the local
backend byte for byte, resume, a failed task, Ctrl-C, and the cluster the backend starts
itself (no log lines, shut down on the way out)."""

from __future__ import annotations

import logging
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import pytest
from interruptible import SIGINT_DEFAULT

from simcrowd.datasets.dataset import check_formats
from simcrowd.datasets.generate import Job, _run_ray, generate, load_source
from simcrowd.errors import GenerateError

#: campus, 3 s: a small scene whose sequences take about a second each.
SEEDS, DURATION = [0, 1, 2], 3.0
#: every format and both kinds of windows: each file the backend ships.
FORMATS, WINDOWS = ("jrdb", "columns", "mot", "windows"), "both"


def _tree(root: Path) -> dict[str, bytes]:
    return {
        str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()
    }


def _labels(out: Path) -> list[str]:
    d = out / "labels" / "labels_2d_stitched"
    return sorted(p.name for p in d.glob("*.json")) if d.is_dir() else []


def _generate(out: Path, seeds, backend: str, workers: int = 2) -> dict:
    return generate(
        ["campus"],
        seeds,
        out,
        workers=workers,
        formats=FORMATS,
        windows=WINDOWS,
        duration=DURATION,
        backend=backend,
        progress=False,
    )


def _idle(ray, cpus: float = 2.0, timeout: float = 30.0) -> bool:
    """Whether the cluster's CPUs are all free again within ``timeout`` seconds."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if ray.available_resources().get("CPU", 0.0) == cpus:
            return True
        time.sleep(0.1)
    return False


def _processes_naming(text: str) -> list[str]:
    """Command lines of the running processes that contain ``text``."""
    lines = []
    for proc in Path("/proc").iterdir():
        try:
            cmd = (proc / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if text in cmd:
            lines.append(cmd)
    return lines


# First in the module: it needs a process without Ray running (the ``ray`` fixture below
# starts the module's cluster at its first use).
@pytest.mark.slow
@pytest.mark.skipif(not Path("/proc").is_dir(), reason="looks for the Ray processes in /proc")
def test_the_cluster_the_backend_starts_is_quiet_and_shut_down(tmp_path, monkeypatch, capfd):
    # No RAY_ADDRESS, no Ray running: generate starts a local cluster (its files in
    # RAY_TMPDIR, a short path for Ray's sockets), prints nothing of Ray's and shuts it
    # down; so does the command line after Ctrl-C.
    ray = pytest.importorskip("ray", reason="the Ray backend needs Ray: pip install -e .[ray]")
    assert not ray.is_initialized()
    ray_tmp = tempfile.mkdtemp(prefix="simcrowd-ray-")
    monkeypatch.delenv("RAY_ADDRESS", raising=False)
    monkeypatch.setenv("RAY_TMPDIR", ray_tmp)
    try:
        assert _generate(tmp_path / "x", [0], "ray")["made"] == ["campus_0000"]
        out, err = capfd.readouterr()
        # The one line Ray's core may print is its one-time notice, on a machine where Ray
        # never ran, that it generated the cluster's authentication token (~/.ray/auth_token):
        # it comes before any log level applies, and it says a secret file was written.
        assert (
            out == ""
            and [ln for ln in err.splitlines() if "Generated new authentication token" not in ln]
            == []
        )
        assert not ray.is_initialized()
        assert list(Path(ray_tmp).glob("ray/session_2*"))  # it did start its own cluster there
        assert _processes_naming(ray_tmp) == []
        _ctrl_c_after_the_first(tmp_path / "y", _cli(tmp_path / "y", "0-3", dict(os.environ)))
        assert _processes_naming(ray_tmp) == []
    finally:
        shutil.rmtree(ray_tmp, ignore_errors=True)


@pytest.fixture(scope="module")
def ray():
    """A local Ray cluster of 2 CPUs for the module; ``generate`` uses it (and leaves it running)."""
    ray = pytest.importorskip("ray", reason="the Ray backend needs Ray: pip install -e .[ray]")
    ray.init(
        num_cpus=2, include_dashboard=False, log_to_driver=False, logging_level=logging.WARNING
    )
    yield ray
    ray.shutdown()


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> dict[str, bytes]:
    """The local backend's files for :data:`SEEDS`."""
    out = tmp_path_factory.mktemp("local") / "d"
    _generate(out, SEEDS, "local", workers=1)
    return _tree(out)


def test_without_ray_the_message_names_the_install_and_nothing_is_written(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "ray", None)  # import ray raises ImportError
    with pytest.raises(GenerateError, match=r"--backend ray needs Ray: pip install -e \.\[ray\]"):
        _generate(tmp_path / "r", [0], "ray")
    assert not (tmp_path / "r").exists()


def test_ray_gives_the_files_of_the_local_backend_byte_for_byte(ray, tmp_path, reference):
    out = tmp_path / "r"
    result = _generate(out, SEEDS, "ray")
    assert (
        result["made"] == ["campus_0000", "campus_0001", "campus_0002"] and result["skipped"] == []
    )
    # manifest + 3 x (2 windows + 2 MOT + 2 JRDB + columns); the manifest records no backend, so it too is equal
    assert len(reference) == 22
    assert _tree(out) == reference
    assert ray.is_initialized() and _idle(ray)  # a cluster it did not start is left running, idle


def test_a_ray_rerun_skips_the_finished_sequences_and_completes_the_rest(ray, tmp_path, reference):
    # Begun with the local backend, completed with Ray: the two write the same files.
    out = tmp_path / "r"
    assert _generate(out, SEEDS[:2], "local", workers=1)["made"] == ["campus_0000", "campus_0001"]
    (out / "labels/labels_2d_stitched/campus_0001.json").unlink()  # an interrupted sequence
    (out / "mot/gt/.campus_0001.txt.x.tmp").write_text("half")  # and its stale temporary
    before = (out / "mot/gt/campus_0000.txt").stat().st_mtime_ns
    result = _generate(out, SEEDS, "ray")
    assert result["made"] == ["campus_0001", "campus_0002"] and result["skipped"] == ["campus_0000"]
    assert (out / "mot/gt/campus_0000.txt").stat().st_mtime_ns == before  # not rewritten
    assert _tree(out) == reference


def _jobs(
    out: Path, formats: list[tuple[str, ...]], durations: list[float] | None = None
) -> list[Job]:
    """campus jobs of seeds 0, 1, ... (``durations`` in seconds, default 2 s each)."""
    src = load_source("campus")
    durations = durations or [2.0] * len(formats)
    return [
        Job(
            scenario=src.scenario,
            sensor=src.sensor,
            seed=k,
            sequence=f"campus_{k:04d}",
            out=str(out),
            formats=f,
            duration=d,
        )
        for k, (f, d) in enumerate(zip(formats, durations))
    ]


def test_a_task_returns_the_files_in_write_order_and_writes_nothing_under_out(tmp_path):
    # In this process, no Ray: the files come back as bytes (labels last), the output folder
    # stays untouched, so the nodes of a cluster need no shared file system.
    from simcrowd import __version__
    from simcrowd.datasets.generate import _ray_sequence, run_job

    job = _jobs(tmp_path / "never", [("jrdb", "mot", "windows")])[0]
    job = replace(job, windows=("world", "camera"))
    name, files = _ray_sequence(job, __version__)
    assert name == "campus_0000" and not (tmp_path / "never").exists()
    assert [rel for rel, _ in files] == [
        "windows/world/campus_0000.npz",
        "windows/camera/campus_0000.npz",
        "mot/gt/campus_0000.txt",
        "mot/tracks/campus_0000.txt",
        "detections/detections_2d_stitched/campus_0000.json",
        "labels/labels_2d_stitched/campus_0000.json",
    ]
    run_job(replace(job, out=str(tmp_path / "local")))
    assert dict(files) == _tree(tmp_path / "local")
    with pytest.raises(
        GenerateError,
        match=rf"a Ray worker has simcrowd {__version__}, the driver 0.0.0-other: "
        "install the same version on every node",
    ):
        _ray_sequence(job, "0.0.0-other")


@pytest.mark.skipif(
    os.name != "posix", reason="the folders of dead tasks are found by their process ids"
)
def test_a_task_removes_the_folders_that_killed_tasks_left_behind(tmp_path, monkeypatch):
    from simcrowd import __version__
    from simcrowd.datasets.generate import _ray_sequence

    monkeypatch.setattr(tempfile, "tempdir", str(tmp_path))  # the node's temporary folder
    gone = subprocess.run(
        [sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True
    )
    dead = tmp_path / f"simcrowd-generate-{int(gone.stdout)}-abc"  # a task killed mid-way
    (dead / "mot" / "gt").mkdir(parents=True)
    (dead / "mot" / "gt" / ".campus_0000.txt.x.tmp").write_text("half")
    live = tmp_path / f"simcrowd-generate-{os.getpid()}-def"  # a task still running
    live.mkdir()
    other = tmp_path / "simcrowd-generate-notapid"
    other.mkdir()
    _ray_sequence(_jobs(tmp_path / "o", [("mot",)])[0], __version__)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        [live.name, other.name]
    )  # its own folder removed too


def test_a_failed_task_raises_its_error_at_once_and_keeps_the_finished_sequences(ray, tmp_path):
    # The second job fails inside its task (write_sequence refuses the format); with one
    # task at a time the first has finished, the third never starts.
    out = tmp_path / "e"
    done: list[str] = []
    t0 = time.monotonic()
    with pytest.raises(ValueError) as info:
        _run_ray(_jobs(out, [("mot",), ("bogus",), ("mot",)]), 1, done.append)
    assert time.monotonic() - t0 < 60
    assert str(info.value) == f"formats: {check_formats(('bogus',))}"  # its own one line
    assert isinstance(info.value.__cause__, ray.exceptions.RayTaskError)  # the worker's traceback
    assert done == ["campus_0000"]
    assert sorted(str(p.relative_to(out)) for p in out.rglob("*") if p.is_file()) == [
        "mot/gt/campus_0000.txt",
        "mot/tracks/campus_0000.txt",
    ]
    assert _idle(ray)


def test_an_interruption_cancels_the_tasks_in_flight_and_nothing_more_is_written(ray, tmp_path):
    out = tmp_path / "i"
    done: list[str] = []

    def on_done(name: str) -> None:
        done.append(name)
        raise KeyboardInterrupt  # Ctrl-C as the first sequence is written

    # Two at once: a short sequence and a long one (120 s of campus, tens of seconds of
    # work); the long one is cancelled as the first is written, the rest never start.
    with pytest.raises(KeyboardInterrupt):
        _run_ray(_jobs(out, [("mot",)] * 6, [1.0, 120.0, 1.0, 1.0, 1.0, 1.0]), 2, on_done)
    assert done == ["campus_0000"]
    files = _tree(out)
    assert sorted(files) == ["mot/gt/campus_0000.txt", "mot/tracks/campus_0000.txt"]
    assert _idle(ray, timeout=5.0)  # the long task stopped at once
    time.sleep(0.5)
    assert _tree(out) == files


def _cli(out: Path, seeds: str, env: dict[str, str]) -> subprocess.Popen:
    """``simcrowd generate campus --backend ray --workers 2`` in a process of environment ``env``."""
    code = "import sys; from simcrowd.cli import main; sys.exit(main(sys.argv[1:]))"
    args = [
        "generate",
        "campus",
        "--seeds",
        seeds,
        "--duration",
        "4",
        "--formats",
        "jrdb",
        "--backend",
        "ray",
        "--workers",
        "2",
        "--no-progress",
        "--out",
        str(out),
    ]
    return subprocess.Popen(
        [sys.executable, "-c", code, *args],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        env=env,
        **SIGINT_DEFAULT,
    )


def _ctrl_c_after_the_first(out: Path, proc: subprocess.Popen) -> list[str]:
    t0 = time.monotonic()
    while not _labels(out):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() - t0 < 120, "no sequence finished"
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=60) == 130, proc.communicate()
    assert proc.communicate()[1].decode().strip().endswith("interrupted")
    kept = _labels(out)
    time.sleep(1.0)
    assert _labels(out) == kept and 1 <= len(kept) < 4  # no worker goes on writing
    return kept


@pytest.mark.slow
def test_ctrl_c_on_a_cluster_given_by_ray_address(ray, tmp_path):
    # The command line joins the running cluster (RAY_ADDRESS), is interrupted after its
    # first sequence, leaves the cluster idle; the rerun gives the files of a whole run.
    env = {**os.environ, "RAY_ADDRESS": ray.get_runtime_context().gcs_address}
    whole, out = tmp_path / "whole", tmp_path / "interrupted"
    generate(["campus"], [0, 1, 2, 3], whole, duration=4.0, formats=("jrdb",), progress=False)
    _ctrl_c_after_the_first(out, _cli(out, "0-3", env))
    assert _idle(ray)
    proc = _cli(out, "0-3", env)
    assert proc.wait() == 0, proc.communicate()
    assert _tree(out) == _tree(whole)
