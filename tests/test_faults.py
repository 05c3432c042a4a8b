"""Fault injection: the result folder as a transaction (issue 19, cases 1-5 and 11).

Each test injects one fault into a sweep of the stand-in studies (tests/_fake_study.py: cheap,
deterministic points) and checks two things: the sweep says what happened in one line, with the
exit status of its kind and no traceback; and the next plain sweep writes the table a clean run
writes, or refuses with one line saying what to do.

- two sweeps at once into one folder (case 1);
- SIGKILL and SIGTERM of the main process with 2 workers: no worker alive 10 s later, no part
  written after the end is used (case 2);
- SIGINT in each phase: loading, kernel warm-up, compute, finalisation (case 3);
- a truncated, a random-bytes, a deleted and a foreign part, a torn index and a torn identity
  (cases 4 and 5);
- a full disk (a 1 MB tmpfs, where this process may mount one), a read-only folder, an
  unreachable dask scheduler (case 4);
- a point that runs past its time limit (case 11).
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest
from click.testing import CliRunner
from conftest import REPO_ROOT, subprocess_env

from arcstudy.cli import main
from arcstudy.sweep import runner
from arcstudy.sweep.config import parse_config
from arcstudy.sweep.runner import FolderBusyError, run_sweep
from arcstudy.sweep.store import LOCK_FILE, PARTS_DIR, FolderLock, PartStore, SweepAbandoned

RADII = "{start: 0.0, stop: 0.95, num: 20}"
#: The fake study raises at radius 0.3 on purpose (exit 3): its clean sweep's exit status.
FAKE_EXIT = 3


@pytest.fixture(autouse=True)
def _restore_signals(monkeypatch):
    """The CLI installs a SIGTERM handler in this process when a test invokes it: undo that."""
    previous = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM, signal.SIGALRM)}
    monkeypatch.delenv("ARCSTUDY_FAKE_HANG", raising=False)
    yield
    for signum, handler in previous.items():
        signal.signal(signum, handler)


def _write_config(folder: Path, name: str, study: str = "fake", radii: str = RADII, extra: str = "") -> Path:
    path = folder / f"{name}.yaml"
    path.write_text(f"study: {study}\nsweep:\n  radius: {radii}\n  step_angle: [0.12, 0.24]\n{extra}")
    return path


def _cli(*args: str, **env: str):
    """The CLI in this process (the stand-in studies are registered by ``fake_studies``)."""
    for key, value in env.items():
        os.environ[key] = value
    try:
        return CliRunner().invoke(main, [str(a) for a in args])
    finally:
        for key in env:
            os.environ.pop(key, None)


def _one_line_errors(stderr: str) -> list[str]:
    assert "Traceback" not in stderr, stderr
    return [line for line in stderr.splitlines() if line.startswith("error: ")]


def _clean_table(tmp_path: Path, config: Path, name: str) -> pd.DataFrame:
    result = _cli("sweep", config, "--out", tmp_path / "clean", "-q")
    assert result.exit_code in (0, 1, FAKE_EXIT), result.output
    return pd.read_parquet(tmp_path / "clean" / name / "fake.parquet")


def _like_clean(rerun, tmp_path: Path, config: Path, out: Path, tables: tuple[str, ...] = ("fake",)) -> None:
    """The rerun after a fault: the exit status and every table of a clean run of ``config``."""
    clean = _cli("sweep", config, "--out", tmp_path / "clean", "-q")
    assert rerun.exit_code == clean.exit_code, (rerun.output, clean.output)
    assert "Traceback" not in rerun.output
    for table in tables:
        pd.testing.assert_frame_equal(_table(out, config.stem, table), _table(tmp_path / "clean", config.stem, table))


def _table(out: Path, name: str, table: str = "fake") -> pd.DataFrame:
    return pd.read_parquet(out / name / f"{table}.parquet")


def _saved(folder: Path) -> int:
    points = set()
    for index in (folder / PARTS_DIR).glob("part-*.json"):
        try:
            points.update(json.loads(index.read_text())["points"])
        except (OSError, ValueError, KeyError):
            pass
    return len(points)


def _children(pid: int) -> list[int]:
    """Process ids whose parent is ``pid`` (from /proc)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                found.append(int(entry.name))
    return found


def _alive(pid: int) -> bool:
    try:
        status = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return False
    return "\nState:\tZ" not in status  # a zombie has ended; only its exit status is left


def _start(command: list[str], **env: str) -> subprocess.Popen:
    """The CLI as a child that handles SIGINT as a terminal would start it."""
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        return subprocess.Popen([sys.executable, "-m", "arcstudy.cli", *command], cwd=REPO_ROOT,
                                env=subprocess_env(**env), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    finally:
        signal.signal(signal.SIGINT, previous)


def _wait_for(condition, child: subprocess.Popen | None = None, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while not condition():
        if child is not None and child.poll() is not None:
            _, stderr = child.communicate()
            pytest.fail(f"the sweep ended first (exit {child.returncode}): {stderr}")
        if time.monotonic() > deadline:
            pytest.fail("timed out")
        time.sleep(0.05)


# --- case 1: one writer per folder ----------------------------------------------------------------

@pytest.mark.slow  # real processes: ~30 s on the loaded host
def test_a_second_sweep_into_a_busy_folder_is_refused_naming_the_first(tmp_path, fake_studies):
    """A sweep is running (another process); a second into the same folder exits 2 naming its pid,
    and the first one's table is complete. With --wait the second runs once the first has ended."""
    config = _write_config(tmp_path, "busy")
    out = tmp_path / "out"
    first = _start(["sweep", str(config), "--out", str(out), "-q", "-j1"], ARCSTUDY_FAKE_SLEEP="0.1")
    _wait_for(lambda: _saved(out / "busy") >= 2, first)  # it holds the lock and has committed parts

    second = _cli("sweep", config, "--out", out, "-q")
    assert second.exit_code == 2, second.output
    [line] = _one_line_errors(second.stderr)
    assert f"pid {first.pid}" in line and "--wait" in line
    _, stderr = first.communicate(timeout=120)
    assert first.returncode == FAKE_EXIT, stderr
    clean = _clean_table(tmp_path, config, "busy")
    pd.testing.assert_frame_equal(_table(out, "busy"), clean)  # all 40 points, none lost

    # --wait: queued behind a holder that lets go after a second
    lock = FolderLock(out / "busy").acquire()
    started = time.monotonic()
    import threading

    threading.Timer(1.0, lock.release).start()
    waited = _cli("sweep", config, "--out", out, "-q", "--wait")
    assert waited.exit_code == FAKE_EXIT, waited.output
    assert time.monotonic() - started >= 1.0
    pd.testing.assert_frame_equal(_table(out, "busy"), clean)


@pytest.mark.slow  # real processes: ~30 s on the loaded host
def test_the_lock_is_released_when_its_holder_dies(tmp_path, fake_studies):
    """The kernel drops an flock with its process: a SIGKILLed sweep leaves no stale lock."""
    config = _write_config(tmp_path, "stale")
    out = tmp_path / "out"
    child = _start(["sweep", str(config), "--out", str(out), "-q", "-j1"], ARCSTUDY_FAKE_SLEEP="0.1")
    _wait_for(lambda: _saved(out / "stale") >= 2, child)
    child.kill()
    child.communicate(timeout=30)
    with FolderLock(out / "stale").acquire():  # would raise FolderLocked if the lock had survived
        pass
    rerun = _cli("sweep", config, "--out", out, "-q")
    assert rerun.exit_code == FAKE_EXIT, rerun.output
    assert "resumed)" in rerun.stdout
    pd.testing.assert_frame_equal(_table(out, "stale"), _clean_table(tmp_path, config, "stale"))


# --- case 2: workers die with their sweep ---------------------------------------------------------

@pytest.mark.slow  # a real 2-worker sweep and a 10 s watch: ~50 s on the loaded host
@pytest.mark.parametrize("signum", [signal.SIGKILL, signal.SIGTERM], ids=["SIGKILL", "SIGTERM"])
def test_workers_end_with_a_killed_sweep(tmp_path, fake_studies, signum):
    """The main process of a 2-worker sweep is killed (SIGTERM: `timeout`, SLURM, systemd); 10 s
    later none of its workers is alive, no part appeared after its end, and the rerun resumes to
    the clean table. SIGTERM is exit 143 with the interrupted line."""
    config = _write_config(tmp_path, "killed", radii="{start: 0.0, stop: 0.95, num: 40}")
    out = tmp_path / "out"
    folder = out / "killed"
    child = _start(["sweep", str(config), "--out", str(out), "-q", "-j2", "--batch-size", "4"],
                   ARCSTUDY_FAKE_SLEEP="0.2")
    _wait_for(lambda: _saved(folder) >= 8, child)
    workers = _children(child.pid)
    assert len(workers) >= 2, workers  # the two loky workers (and loky's resource tracker)
    child.send_signal(signum)
    _, stderr = child.communicate(timeout=60)
    ended = time.monotonic()
    if signum == signal.SIGTERM:
        assert child.returncode == 143, stderr
        assert "interrupted: " in stderr and " of 80 points saved" in stderr and "Traceback" not in stderr
    else:
        assert child.returncode == -signal.SIGKILL
    while any(_alive(pid) for pid in workers) and time.monotonic() - ended < 10.0:
        time.sleep(0.1)
    assert not [pid for pid in workers if _alive(pid)], "workers outlived their sweep by 10 s"
    parts = sorted(p.name for p in (folder / PARTS_DIR).glob("part-*"))
    time.sleep(1.0)
    assert sorted(p.name for p in (folder / PARTS_DIR).glob("part-*")) == parts  # nobody writes any more

    _like_clean(_cli("sweep", config, "--out", out, "-q"), tmp_path, config, out)


def test_a_worker_of_an_ended_sweep_commits_nothing(tmp_path, fake_studies):
    """An orphaned worker holds a store with its sweep's token: once another run holds the lock,
    or the folder is gone, its commit raises and writes nothing, and never recreates the folder."""
    config = parse_config({"study": "fake_clean", "sweep": {"radius": [0.1, 0.2]}}, default_name="orphan")
    spec = config.spec
    records = [runner.run_point_tables(spec, None, point) for point in runner.expand(config)]
    tables = [(name, spec.declaration(name)) for name in spec.table_names()]
    folder = tmp_path / "orphan"
    old = FolderLock(folder).acquire()
    orphan = PartStore(folder, "hash", old.token)
    orphan.parts_dir.mkdir()
    orphan.write_part(records[:1], tables)  # while its sweep holds the lock: committed
    old.release()
    with FolderLock(folder).acquire():  # the next sweep
        with pytest.raises(SweepAbandoned):
            orphan.write_part(records[1:], tables)
    assert len(list(orphan.parts_dir.glob("part-*.json"))) == 1
    shutil.rmtree(folder)
    with pytest.raises(SweepAbandoned):
        orphan.write_part(records[1:], tables)
    assert not folder.exists()


def test_a_part_of_an_ended_run_that_appears_during_a_sweep_is_not_used(tmp_path, fake_studies, monkeypatch):
    """A part committed under another run's token while this sweep runs (an orphan that slipped
    past its checks) is discarded with a line, and the table is the clean one."""
    config = parse_config({"study": "fake_clean", "sweep": {"radius": [0.1, 0.2, 0.4]}}, default_name="late")
    spec = config.spec
    records = [runner.run_point_tables(spec, None, point) for point in runner.expand(config)]
    forged = [dict(records[1], status="forged")]
    folder = tmp_path / "late"
    real_warm_up = runner._warm_up

    def warm_up_then_orphan_commits(*args):
        real_warm_up(*args)
        store = PartStore(folder, runner.config_hash(config), None)  # someone else's run
        store.write_part(forged, [(name, spec.declaration(name)) for name in spec.table_names()])

    monkeypatch.setattr(runner, "_warm_up", warm_up_then_orphan_commits)
    said = []
    result = run_sweep(config, tmp_path, progress=False, say=said.append)
    assert result.status_counts == {"ok": 3}
    assert any("written by a sweep that had already ended" in line for line in said), said
    clean = run_sweep(config, tmp_path / "clean", progress=False).read_table()
    pd.testing.assert_frame_equal(result.read_table(), clean)


# --- case 3: signals in every phase ---------------------------------------------------------------

def _signal_during(patch, target, name, signum, wait: float = 5.0):
    """Replace ``target.name`` by a function that sends this process ``signum`` and waits for it."""
    real = getattr(target, name)

    def interrupted(*args, **kwargs):
        os.kill(os.getpid(), signum)
        time.sleep(wait)  # the handler raises in here (unless the signal is held back)
        return real(*args, **kwargs)

    patch.setattr(target, name, interrupted)


PHASES = {
    "loading": ("arcstudy.sweep.compose", "load_composed"),
    "warm-up": (runner, "_warm_up"),
    "compute": (runner, "run_chunk"),
    "finalisation": (runner, "_stage_tables"),
    "publishing": (PartStore, "clear"),  # inside the renames of the tables and the manifest
}


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
@pytest.mark.parametrize("phase", list(PHASES))
def test_a_signal_in_any_phase_stops_cleanly_and_resumably(tmp_path, fake_studies, phase, signum):
    """SIGINT or SIGTERM while configs load, kernels warm up, points run, tables are written: exit
    130 or 143 with "interrupted: N of M points saved", no traceback, no final table without its
    manifest (nor the reverse); the rerun gives the clean table. While the tables and manifest are
    renamed into place the signal is held back until they all are."""
    import importlib

    config = _write_config(tmp_path, "phase", radii="[0.1, 0.2, 0.4]")
    out = tmp_path / "out"
    target, name = PHASES[phase]
    # a process started in the background by a shell without job control (nohup ... &) inherits
    # SIGINT ignored, and Python then raises no KeyboardInterrupt: the test is of the CLI's handling
    # of an interrupt, so it runs with Python's own handler whatever it inherited
    held = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with pytest.MonkeyPatch.context() as patch:
            _signal_during(patch, importlib.import_module(target) if isinstance(target, str) else target, name,
                           signum, wait=0.3 if phase == "publishing" else 5.0)
            stopped = _cli("sweep", config, "--out", out, "-q")
    finally:
        signal.signal(signal.SIGINT, held)
    assert stopped.exit_code == (143 if signum == signal.SIGTERM else 130), stopped.output
    assert "Traceback" not in stopped.output and "Aborted" not in stopped.output
    [line] = [line for line in stopped.stderr.splitlines() if line.startswith("interrupted: ")]
    folder = out / "phase"
    if phase == "loading":
        assert "no points saved" in line and not folder.exists()
    elif phase == "publishing":
        assert "6 of 6 points saved" in line and "complete" in line
        assert (folder / "manifest.json").exists() and (folder / "fake.parquet").exists()
        assert not (folder / PARTS_DIR).exists()
    else:
        assert " of 6 points saved" in line
        assert not (folder / "manifest.json").exists() and not (folder / "fake.parquet").exists()
        assert not list(folder.glob(".*.tmp"))
    rerun = _cli("sweep", config, "--out", out, "-q")
    assert rerun.exit_code == 0, rerun.output  # no point of these radii fails
    pd.testing.assert_frame_equal(_table(out, "phase"), _clean_table(tmp_path, config, "phase"))


# --- cases 4 and 5: parts that are not what their index says --------------------------------------

def _truncate(part: Path, data: list[Path]) -> None:
    data[0].write_bytes(data[0].read_bytes()[:50])


def _random_bytes(part: Path, data: list[Path]) -> None:
    data[0].write_bytes(os.urandom(data[0].stat().st_size))  # same size: only the CRC can tell


def _delete_data(part: Path, data: list[Path]) -> None:
    data[0].unlink()


def _torn_index(part: Path, data: list[Path]) -> None:
    part.write_text(part.read_text()[:30])


def _torn_identity(part: Path, data: list[Path]) -> None:
    (part.parent / "config.json").write_text('{"config_hash": "ab')


CORRUPTIONS = {"truncated": _truncate, "random-bytes": _random_bytes, "deleted-data": _delete_data,
               "torn-index": _torn_index, "torn-identity": _torn_identity}


def _interrupted(tmp_path: Path, config: Path, out: Path, radius: str = "0.5") -> Path:
    stopped = _cli("sweep", config, "--out", out, "-q", "--batch-size", "2", ARCSTUDY_FAKE_INTERRUPT=radius)
    assert stopped.exit_code == 130, stopped.output
    return out / config.stem


@pytest.mark.parametrize("kind", list(CORRUPTIONS))
def test_a_damaged_part_is_discarded_with_one_line_and_recomputed(tmp_path, fake_studies, kind):
    """Parts of an interrupted sweep, one damaged: the rerun names it in one warning line, computes
    its points again, and writes the clean table (exit status as a clean run's)."""
    config = _write_config(tmp_path, "damaged")
    folder = _interrupted(tmp_path, config, tmp_path / "out")
    index = sorted((folder / PARTS_DIR).glob("part-*.json"))[1]
    data = [folder / PARTS_DIR / d["file"] for d in json.loads(index.read_text())["files"].values()]
    CORRUPTIONS[kind](index, data)

    rerun = _cli("sweep", config, "--out", tmp_path / "out", "-q")
    assert rerun.exit_code == FAKE_EXIT, rerun.output
    assert "Traceback" not in rerun.output
    warnings = [line for line in rerun.stderr.splitlines() if line.startswith("warning: ")]
    assert len(warnings) == 1, rerun.stderr
    expected = {"truncated": "torn", "random-bytes": "checksum", "deleted-data": "missing",
                "torn-index": "unreadable index", "torn-identity": "config.json: unreadable"}[kind]
    assert expected in warnings[0] and "discarded" in warnings[0], warnings
    pd.testing.assert_frame_equal(_table(tmp_path / "out", "damaged"), _clean_table(tmp_path, config, "damaged"))


def test_a_foreign_part_is_discarded(tmp_path, fake_studies):
    """A part of another config (same name: another sweep's orphan wrote it) among this sweep's
    parts: discarded as foreign, named, its points computed for this config."""
    mine = _write_config(tmp_path, "shared")
    other_dir = tmp_path / "other"
    other_dir.mkdir()
    other = _write_config(other_dir, "shared", extra="fake: {scale: 3.0}\n")
    theirs = _interrupted(tmp_path, other, tmp_path / "theirs")
    folder = _interrupted(tmp_path, mine, tmp_path / "out")
    foreign = sorted(theirs.joinpath(PARTS_DIR).glob("part-*"))
    mine_before = {p.name for p in folder.joinpath(PARTS_DIR).glob("part-*")}
    for path in foreign:
        shutil.copy(path, folder / PARTS_DIR / path.name.replace("part-0", "part-9"))
    assert mine_before.isdisjoint(p.name for p in folder.joinpath(PARTS_DIR).glob("part-9*"))

    rerun = _cli("sweep", mine, "--out", tmp_path / "out", "-q")
    assert rerun.exit_code == FAKE_EXIT, rerun.output
    warnings = [line for line in rerun.stderr.splitlines() if line.startswith("warning: ")]
    assert warnings and all("foreign" in line for line in warnings), rerun.stderr
    pd.testing.assert_frame_equal(_table(tmp_path / "out", "shared"), _clean_table(tmp_path, mine, "shared"))


# --- case 4: the environment ----------------------------------------------------------------------

def _mount_tmpfs(path: Path, options: str) -> None:
    path.mkdir(parents=True, exist_ok=True)
    done = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(path)], capture_output=True, text=True)
    if done.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here (needs root or CAP_SYS_ADMIN): {done.stderr.strip()}")


def test_a_full_disk_is_exit_4_in_one_line_and_resumes_once_there_is_room(tmp_path, fake_studies):
    """A 100 kB tmpfs fills up while 40-row series are committed: exit 4, one line naming the disk
    as full and saying what to do; nothing torn is left: with room again, the rerun resumes to
    the clean table."""
    disk = tmp_path / "disk"
    _mount_tmpfs(disk, "size=100k")
    try:
        config = _write_config(tmp_path, "full", study="fake_rows", radii="{start: 0.0, stop: 0.95, num: 60}")
        full = _cli("sweep", config, "--out", disk, "-q", "--batch-size", "4")
        assert full.exit_code == 4, full.output
        [line] = _one_line_errors(full.stderr)
        assert "No space left on device" in line and "free some space" in line and "resume" in line
        subprocess.run(["mount", "-o", "remount,size=20m", str(disk)], check=True)
        rerun = _cli("sweep", config, "--out", disk, "-q")
        assert "resumed)" in rerun.stdout, rerun.output
        _like_clean(rerun, tmp_path, config, disk, ("fake", "series"))
    finally:
        subprocess.run(["umount", "-l", str(disk)], check=False)


def test_a_read_only_folder_is_exit_4_in_one_line(tmp_path, fake_studies):
    config = _write_config(tmp_path, "ro")
    if os.geteuid() == 0:
        out = tmp_path / "ro-disk"
        _mount_tmpfs(out, "ro,size=1m")
    else:
        out = tmp_path / "ro-dir"
        out.mkdir()
        out.chmod(0o555)
    try:
        for _ in range(2):  # and the next plain sweep refuses the same way
            result = _cli("sweep", config, "--out", out, "-q")
            assert result.exit_code == 4, result.output
            [line] = _one_line_errors(result.stderr)
            assert ("Read-only file system" in line and "choose another --out" in line) or "Permission denied" in line
    finally:
        if os.geteuid() == 0:
            subprocess.run(["umount", "-l", str(out)], check=False)
        else:
            out.chmod(0o755)


def test_an_unreachable_scheduler_is_exit_4_and_writes_nothing(tmp_path, fake_studies):
    pytest.importorskip("distributed")
    import dask

    config = _write_config(tmp_path, "nosched")
    out = tmp_path / "out"
    with dask.config.set({"distributed.comm.timeouts.connect": "2s"}):
        result = _cli("sweep", config, "--out", out, "-q", "--scheduler", "tcp://127.0.0.1:9")
    assert result.exit_code == 4, result.output
    [line] = _one_line_errors(result.stderr)
    assert "cannot reach the dask scheduler at tcp://127.0.0.1:9" in line
    assert not (out / "nosched").exists()  # no .parts/config.json left behind


def test_a_folder_locked_in_this_process_is_refused_by_the_library(tmp_path, fake_studies):
    config = parse_config({"study": "fake_clean", "sweep": {"radius": [0.1]}}, default_name="held")
    with FolderLock(tmp_path / "held").acquire():
        with pytest.raises(FolderBusyError, match=f"pid {os.getpid()}"):
            run_sweep(config, tmp_path, progress=False)
    assert (tmp_path / "held" / LOCK_FILE).exists()
    assert run_sweep(config, tmp_path, progress=False).ok


# --- case 11: a point without end ----------------------------------------------------------------

@pytest.mark.parametrize("workers", [1, pytest.param(2, marks=pytest.mark.slow)])
def test_a_point_past_its_time_limit_is_a_timeout_row_and_the_sweep_goes_on(tmp_path, fake_studies, monkeypatch,
                                                                             workers):
    """The point at radius 0.4 would run a minute; with --point-timeout 1 it becomes a row of status
    "timeout" (a result: exit 1) and the other points are what a clean run gives."""
    config = _write_config(tmp_path, "slow", study="fake_clean", radii="[0.1, 0.4, 0.6]")
    out = tmp_path / "out"
    command = ["sweep", str(config), "--out", str(out), "-q", "--point-timeout", "1", "-j", str(workers)]
    started = time.monotonic()
    if workers == 1:
        monkeypatch.setenv("ARCSTUDY_FAKE_HANG", "0.4")
        result = _cli(*command)
        code, stdout = result.exit_code, result.stdout
    else:  # fresh workers, that see the variable (loky's reused ones keep the environment they started with)
        child = _start(command, ARCSTUDY_FAKE_HANG="0.4")
        stdout, stderr = child.communicate(timeout=120)
        code = child.returncode
    assert code == 1, stdout
    assert "(timeout: 2)" in stdout and time.monotonic() - started < 60
    table = _table(out, "slow", "clean")
    timed_out = table[table["status"] == "timeout"]
    assert sorted(timed_out["radius"]) == [0.4, 0.4]
    assert (timed_out["error"].str.contains("run.point_timeout = 1 s")).all() and timed_out["value"].isna().all()
    monkeypatch.delenv("ARCSTUDY_FAKE_HANG", raising=False)
    clean = _cli("sweep", config, "--out", tmp_path / "clean", "-q")
    assert clean.exit_code == 0
    expected = _table(tmp_path / "clean", "slow", "clean")
    fine = table["status"] == "ok"
    pd.testing.assert_frame_equal(table[fine], expected[fine])


def test_sweep_help_lists_the_exit_codes():
    text = CliRunner().invoke(main, ["sweep", "--help"]).output
    for code in ("0    ok", "1    some points", "2    bad config", "3    some point raised", "4    environment",
                 "130  interrupted"):
        assert code in text, text
    assert "--wait" in text and "--point-timeout" in text and "--debug" in text


def test_report_into_a_folder_chain_that_does_not_exist_is_exit_2_and_creates_nothing(tmp_path):
    result = CliRunner().invoke(main, ["report", str(tmp_path / "nothing"), "--html",
                                       str(tmp_path / "no" / "such" / "r.html")])
    assert result.exit_code == 2, result.output
    assert not (tmp_path / "no").exists()


def test_a_broken_report_figure_is_exit_3_naming_it_and_debug_shows_the_traceback(tmp_path, fake_studies):
    """A figure that raises: exit 3, one line naming the folder and the figure, no traceback and no
    HTML; with --debug, the traceback as well."""
    from test_report import stability_table, write_result_dir

    folder = write_result_dir(tmp_path, "fig08-broken", stability_table().drop(columns=["radius"]),
                              reproduces=("fig08",))
    html = tmp_path / "r.html"
    plain = CliRunner().invoke(main, ["report", str(folder), "--html", str(html)])
    assert plain.exit_code == 3, plain.output
    lines = _one_line_errors(plain.stderr)
    assert any(str(folder) in line and "Fig. 8" in line for line in lines), lines
    assert not html.exists()
    debug = CliRunner().invoke(main, ["report", str(folder), "--html", str(html), "--debug"])
    assert debug.exit_code == 3 and "Traceback (most recent call last)" in debug.stderr
