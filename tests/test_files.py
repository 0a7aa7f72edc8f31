"""Files that cannot be lost, clobbered or silently damaged, whatever the user does.

The engine is replaced by a cheap deterministic stand-in (``kill_run.fake_chunk``)
wherever only the file handling is under test; the physics of checkpoint and resume
(a resumed run is bitwise the uninterrupted one) is tested with the real engine in
``test_reliability.py``.
"""

import json
import os
import signal
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest
import xarray as xr

import dualrotor_jax as dj
from dualrotor_jax._cli.main import main
from dualrotor_jax._results import checkpoint as checkpoint_module
from dualrotor_jax._results import files as files_module
from dualrotor_jax._results.checkpoint import Checkpoint, partial_path, read_partial
from dualrotor_jax._results.integrity import result_digest
from dualrotor_jax._results.lock import OutputLock, lock_path
from dualrotor_jax._study import executor
from kill_run import fake_chunk

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

STUDY = """
[study]
name = "{name}"
chunk_size = 1
[grid]
e1 = [{e1}]
[speeds]
values = [400, 450, 500]
[solver]
settle_time = "0.1 s"
record_revolutions = 5
"""
A = STUDY.format(name="a", e1='"3 um", "4 um", "5 um"')
B = STUDY.format(name="b", e1='"6 um", "7 um"')


@pytest.fixture
def fake_engine(monkeypatch):
    monkeypatch.setattr(executor, "integrate_chunk", fake_chunk)


@pytest.fixture
def studies(tmp_path):
    a, b = tmp_path / "a.toml", tmp_path / "b.toml"
    a.write_text(A)
    b.write_text(B)
    return a, b


def _run(*args):
    return main(["run", *map(str, args), "--no-progress"])


def _data(path):
    ds = dj.load(path)
    return {k: ds[k].values for k in ds.data_vars}


def _same_data(path, reference) -> bool:
    got = _data(path)
    return set(got) == set(reference) and all(got[k].tobytes() == reference[k].tobytes() for k in got)


@pytest.fixture
def reference_a(fake_engine, studies, tmp_path):
    """The data of an uninterrupted run of study A."""
    out = tmp_path / "reference_a.h5"
    assert _run(studies[0], "-o", out) == 0
    return _data(out)


# -- the output is reserved for the whole run ----------------------------------------
def test_a_second_run_is_refused_while_the_first_is_alive_and_a_dead_ones_lock_is_taken_over(
    fake_engine, studies, tmp_path, capsys
):
    out = tmp_path / "out.h5"
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys, time; from dualrotor_jax._results.lock import OutputLock; "
         "OutputLock(sys.argv[1]).acquire(); print('locked', flush=True); time.sleep(600)", str(out)],
        cwd=ROOT, stdout=subprocess.PIPE, text=True,
    )
    try:
        assert holder.stdout.readline().strip() == "locked"
        assert _run(studies[0], "-o", out) == 2
        err = capsys.readouterr().err
        assert f"being written by process {holder.pid}" in err and len(err.strip().splitlines()) == 1
        assert not out.exists() and not partial_path(out).exists()
    finally:
        holder.send_signal(signal.SIGKILL)
        holder.wait()
    assert lock_path(out).exists()  # left behind by the killed holder
    assert _run(studies[0], "-o", out) == 0
    err = capsys.readouterr().err
    assert f"left by process {holder.pid}" in err and "no longer running" in err
    assert not lock_path(out).exists() and not partial_path(out).exists()


def test_the_lock_is_exclusive_within_one_process_too(tmp_path):
    with OutputLock(tmp_path / "x.h5"):
        with pytest.raises(dj.InputError, match="being written by process"):
            OutputLock(tmp_path / "x.h5").acquire()
    with OutputLock(tmp_path / "x.h5") as again:
        assert again.stale is None  # released cleanly: nothing stale


# -- names and modes -------------------------------------------------------------------
def test_output_names_come_only_from_o_or_a_bare_study_name(fake_engine, tmp_path, monkeypatch):
    work = tmp_path / "work"
    work.mkdir()
    study = work / "escape.toml"
    study.write_text(STUDY.format(name="../../escape", e1='"3 um"'))
    monkeypatch.chdir(work)
    assert _run(study) == 0
    assert (work / "escape.h5").is_file()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["work"]  # nothing written above the cwd


def test_an_output_equal_to_the_study_file_is_refused(studies, capsys):
    a = studies[0]
    assert _run(a, "-o", a) == 2
    assert "is the input" in capsys.readouterr().err
    assert a.read_text() == A


def _tiny_result() -> xr.Dataset:
    """The smallest dataset shaped as a sweep (direction, speed)."""
    return xr.Dataset({"x": (("direction", "speed"), np.zeros((2, 3)))},
                      coords={"direction": ["up", "down"], "speed": [400.0, 450.0, 500.0]})


def test_modes_follow_the_umask(tmp_path):
    old = os.umask(0o027)
    try:
        path = dj.save(_tiny_result(), tmp_path / "r.h5")
        cp = Checkpoint(tmp_path / "r.h5.partial", "d", 1, definition={}).start()
        with OutputLock(tmp_path / "r.h5") as lock:
            lock_mode = os.stat(lock.path).st_mode & 0o777
    finally:
        os.umask(old)
    assert os.stat(path).st_mode & 0o777 == 0o640
    assert os.stat(cp.path).st_mode & 0o777 == 0o640
    assert lock_mode == 0o640


def test_save_fsyncs_the_file_before_the_rename_and_the_folder_after(tmp_path, monkeypatch):
    events = []
    real_fsync, real_replace = os.fsync, os.replace

    def fsync(fd):
        events.append("fsync-folder" if os.path.isdir(f"/proc/self/fd/{fd}") else "fsync-file")
        real_fsync(fd)

    def replace(src, dst):
        events.append("rename")
        real_replace(src, dst)

    monkeypatch.setattr(files_module.os, "fsync", fsync)
    monkeypatch.setattr(files_module.os, "replace", replace)
    dj.save(_tiny_result(), tmp_path / "r.h5")
    assert events.index("fsync-file") < events.index("rename") < events.index("fsync-folder")
    assert [p.name for p in tmp_path.iterdir()] == ["r.h5"]  # no temporary left


# -- checkpoints: appended once ----------------------------------------------------------
def test_each_chunk_is_appended_once_and_earlier_bytes_never_change(tmp_path, monkeypatch):
    """Writing chunk k leaves the file's first bytes as they were and adds only the
    record of chunk k: the cost of a checkpoint is its own size, not the run's."""
    written = []
    real_write = os.write
    monkeypatch.setattr(checkpoint_module.os, "write", lambda fd, b: written.append(len(b)) or real_write(fd, b))
    cp = Checkpoint(tmp_path / "p.partial", "d", 8, definition={"name": "x"}).start()
    before = cp.path.read_bytes()
    chunk = {"dynamic_load": np.arange(60.0).reshape(1, 2, 30), "status": np.zeros((1, 2, 30), np.int32)}
    for k in range(8):
        cp.write(k, chunk)
        now = cp.path.read_bytes()
        assert now.startswith(before)
        before = now
    records = written[1:]  # the header, then one write per chunk
    assert len(records) == 8 and max(records) == min(records)
    assert sum(written) == len(before)  # nothing was ever written twice
    log = read_partial(cp.path, {k: 1 for k in range(8)})
    assert sorted(log["chunks"]) == list(range(8)) and not log["damaged"]
    np.testing.assert_array_equal(log["chunks"][5]["dynamic_load"], chunk["dynamic_load"])


# -- integrity -------------------------------------------------------------------------
def test_an_edited_or_damaged_result_is_refused_by_load_and_info(fake_engine, studies, tmp_path, capsys):
    out = tmp_path / "out.h5"
    assert _run(studies[0], "-o", out) == 0
    good = out.read_bytes()
    with h5py.File(out, "r+") as f:  # one float changed; h5py rewrites the fletcher32 checksum
        a = f["dynamic_load"][...]
        a.flat[0] = np.nextafter(a.flat[0], np.inf)
        f["dynamic_load"][...] = a
    with pytest.raises(dj.InputError, match="damaged or edited"):
        dj.load(out)
    assert float(dj.load(out, verify=False).dynamic_load.values.flat[0]) == a.flat[0]  # to inspect it
    capsys.readouterr()
    assert main(["info", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("dualrotor: error:") and "damaged or edited" in err and len(err.splitlines()) == 1
    # storage damage: every 4096th byte of the data region flipped
    raw = bytearray(good)
    for i in range(len(raw) // 2, len(raw), 4096):
        raw[i] ^= 0x5A
    out.write_bytes(bytes(raw))
    with pytest.raises(dj.InputError):
        dj.load(out)


def _stop_at_chunk(monkeypatch, n):
    """The engine stand-in, with the user pressing Ctrl-C at the n-th chunk (one
    thread: one chunk per call, not a round of chunks side by side)."""
    monkeypatch.setenv("DUALROTOR_THREADS", "1")
    calls = {"n": 0}

    def chunk(*args, **kw):
        calls["n"] += 1
        if calls["n"] == n:
            raise KeyboardInterrupt
        return fake_chunk(*args, **kw)

    monkeypatch.setattr(executor, "integrate_chunk", chunk)


def test_a_damaged_or_torn_checkpoint_chunk_is_recomputed_never_carried(
    fake_engine, studies, tmp_path, reference_a, monkeypatch, capsys
):
    a = studies[0]
    out = tmp_path / "out.h5"
    side = partial_path(out)
    _stop_at_chunk(monkeypatch, 3)
    assert _run(a, "-o", out) == 130
    data = bytearray(side.read_bytes())
    last = data.rfind(b"chunk {")
    assert json.loads(data[last + 6 : data.index(b"\n", last)])["index"] == 1
    data[(last + len(data)) // 2] ^= 0x01  # one bit of chunk 1's bytes flipped
    side.write_bytes(bytes(data) + b'chunk {"index": 2, "nbytes": 99999}\n' + b"\x00" * 50)  # a torn record
    assert sorted(read_partial(side)["chunks"]) == [0] and read_partial(side)["damaged"] == [1]
    monkeypatch.setattr(executor, "integrate_chunk", fake_chunk)
    capsys.readouterr()
    assert _run(a, "-o", out, "--resume") == 0
    err = capsys.readouterr().err
    assert "resuming from out.h5.partial: 1 of 3 chunk(s) done" in err and "chunk(s) 1 failed their checksums" in err
    assert _same_data(out, reference_a)
    assert not side.exists()


# -- --resume is resume-or-start; --force never destroys the old result early ---------
def test_resume_or_start_says_which_it_did(fake_engine, studies, tmp_path, reference_a, capsys):
    a, b = studies
    out = tmp_path / "out.h5"
    assert _run(a, "-o", out, "--resume") == 0  # nothing there: starts
    assert "no checkpoint at out.h5.partial: starting the study" in capsys.readouterr().err
    assert _same_data(out, reference_a)
    before = out.read_bytes()
    assert _run(a, "-o", out, "--resume") == 0  # complete: nothing to run, file untouched
    assert "already holds the complete result of this study" in capsys.readouterr().err
    assert out.read_bytes() == before
    assert _run(b, "-o", out, "--resume") == 2  # another study's result: never replaced by --resume
    assert "another study's result" in capsys.readouterr().err
    assert _run(b, "-o", out) == 2  # nor by a plain run
    assert "--force" in capsys.readouterr().err
    assert out.read_bytes() == before
    assert _run(b, "-o", out, "--force") == 0
    assert "stays as it is until the new result is complete" in capsys.readouterr().err
    assert json.loads(dj.load(out).attrs["study"])["name"] == "b"


def test_force_keeps_the_old_result_until_the_new_one_is_whole(fake_engine, studies, tmp_path, monkeypatch, reference_a, capsys):
    a, b = studies
    out = tmp_path / "out.h5"
    assert _run(b, "-o", out) == 0
    old = out.read_bytes()
    _stop_at_chunk(monkeypatch, 2)  # the user stops the run after one chunk
    assert _run(a, "-o", out, "--force") == 130
    assert out.read_bytes() == old  # the old result, whole
    assert sorted(read_partial(partial_path(out))["chunks"]) == [0]
    assert not lock_path(out).exists()
    assert _run(a, "-o", out) == 2  # a checkpoint and an output exist: refused without a flag
    assert out.read_bytes() == old
    monkeypatch.setattr(executor, "integrate_chunk", fake_chunk)
    capsys.readouterr()
    assert _run(a, "-o", out, "--resume", "--force") == 0
    assert "1 of 3 chunk(s) done" in capsys.readouterr().err
    assert _same_data(out, reference_a) and not partial_path(out).exists()


def test_another_studys_checkpoint_is_refused_or_discarded_with_force(fake_engine, studies, tmp_path, capsys):
    a, b = studies
    out = tmp_path / "out.h5"
    Checkpoint(partial_path(out), "0123456789abcdef", 2, definition={}).start()
    assert _run(a, "-o", out, "--resume") == 2
    assert "different study definition" in capsys.readouterr().err
    assert _run(a, "-o", out, "--resume", "--force") == 0
    assert "Discarding it" in capsys.readouterr().err


# -- killed at any point: the output holds the old or the new complete result ---------------
def _kill_run(point, *args, fake=True):
    cmd = [sys.executable, os.path.join(ROOT, "tests", "kill_run.py"), point] + (["--fake-engine"] if fake else [])
    env = {**os.environ, "PYTHONPATH": ROOT}
    return subprocess.run(cmd + ["--", "run", *map(str, args), "--no-progress"], env=env, capture_output=True, text=True,
                          timeout=600)


def _old_or_new(out, old: bytes | None, reference) -> str:
    if not out.exists():
        assert old is None, "the old result is gone"
        return "none"
    if old is not None and out.read_bytes() == old:
        return "old"
    assert _same_data(out, reference), "the output is neither the old nor the new complete result"
    return "new"


CHAIN = [  # (kill point, flags, what the output holds after the kill)
    ("chunk-during:2", [], "old"),
    ("rename-before:1", ["--resume"], "old"),
    ("rename-after:1", ["--resume"], "new"),
]


def test_killed_at_checkpoints_and_at_the_final_rename_the_output_is_old_or_new(fake_engine, studies, tmp_path, reference_a):
    """SIGKILL during a checkpoint append, just before and just after the final
    rename, with --force over an old result: the output path always holds the whole
    old result or the whole new one, and a --resume completes the run."""
    a, b = studies
    out = tmp_path / "out.h5"
    assert _run(b, "-o", out) == 0
    old = out.read_bytes()
    for point, flags, expected in CHAIN:
        killed = _kill_run(point, a, "-o", out, "--force", *flags)
        assert killed.returncode == -signal.SIGKILL, killed.stderr[-2000:]
        assert _old_or_new(out, old, reference_a) == expected, point
    assert partial_path(out).exists() and lock_path(out).exists()  # killed after the rename, before the cleanup
    assert _run(a, "-o", out, "--resume") == 0  # complete already: the leftovers are cleaned up
    assert _old_or_new(out, old, reference_a) == "new"
    assert not partial_path(out).exists() and not lock_path(out).exists()


KILL_POINTS = ["chunk-before:1", "chunk-during:1", "chunk-after:1", "chunk-before:3", "chunk-during:3",
               "chunk-after:3", "save-written:1", "rename-before:1", "rename-after:1"]


@pytest.mark.slow
@pytest.mark.parametrize("force", [False, True], ids=["new-output", "force-over-old"])
@pytest.mark.parametrize("point", KILL_POINTS)
def test_every_kill_point_leaves_old_or_new_and_resume_completes(point, force, fake_engine, studies, tmp_path, reference_a):
    a, b = studies
    out = tmp_path / "out.h5"
    old = None
    if force:
        assert _run(b, "-o", out) == 0
        old = out.read_bytes()
    flags = ["--force"] if force else []
    killed = _kill_run(point, a, "-o", out, *flags)
    assert killed.returncode == -signal.SIGKILL, killed.stderr[-2000:]
    _old_or_new(out, old, reference_a)
    again = _kill_run("none", a, "-o", out, "--resume", *flags)
    assert again.returncode == 0, again.stderr[-2000:]
    assert _same_data(out, reference_a)
    assert not partial_path(out).exists() and not lock_path(out).exists()
    assert not list(tmp_path.glob(".*.tmp"))  # a kill's temporary files are removed by the rerun


@pytest.mark.slow
def test_random_kills_of_the_real_engine_leave_old_or_new(studies, tmp_path):
    """The real engine killed from outside at random moments (seeded), over an old
    result: old or new after each kill; resumed, bitwise the uninterrupted result."""
    a, b = studies
    out = tmp_path / "out.h5"
    assert _kill_run("none", b, "-o", out, fake=False).returncode == 0
    old = out.read_bytes()
    reference = {k: v.values for k, v in dj.read_study(a).run(progress=False).data_vars.items()}
    rng = np.random.default_rng(13)
    env = {**os.environ, "PYTHONPATH": ROOT}
    for delay in rng.uniform(5.0, 40.0, size=4):
        proc = subprocess.Popen([sys.executable, "-m", "dualrotor_jax", "run", str(a), "-o", str(out), "--force",
                                 "--resume", "--no-progress"], cwd=ROOT, env=env, stdout=subprocess.DEVNULL,
                                stderr=subprocess.DEVNULL)
        time.sleep(delay)
        proc.send_signal(signal.SIGKILL)
        proc.wait()
        _old_or_new(out, old, reference)
    assert _kill_run("none", a, "-o", out, "--force", "--resume", fake=False).returncode == 0
    assert _same_data(out, reference)


# -- foreign, unverifiable and other files of the tool ---------------------------------------
def _one_line_err(capsys) -> str:
    err = capsys.readouterr().err.strip()
    assert err.startswith("dualrotor: error:") and len(err.splitlines()) == 1, err
    return err


def test_a_foreign_file_is_refused_by_load_and_info_in_one_line(tmp_path, capsys):
    plain = tmp_path / "plain.h5"  # another program's file that copies the schema tag, no digest
    _tiny_result().assign_attrs(dualrotor_schema=files_module.SCHEMA).to_netcdf(plain, engine="h5netcdf")
    with pytest.raises(dj.InputError, match="no SHA-256 digest"):
        dj.load(plain)
    assert main(["info", str(plain)]) == 2 and "--no-verify" in _one_line_err(capsys)
    assert dj.load(plain, verify=False).sizes["speed"] == 3  # to inspect it, on request
    assert main(["info", str(plain), "--no-verify"]) == 0 and "not verified" in capsys.readouterr().out
    other = xr.Dataset({"a": ("x", np.arange(3.0))})
    with pytest.raises(dj.InputError, match="not a dualrotor-jax result"):
        dj.save(other, tmp_path / "other.h5")
    assert not (tmp_path / "other.h5").exists()
    tagged = tmp_path / "tagged.h5"  # any dataset, tagged and with a matching digest
    stamped = other.assign_attrs(dualrotor_schema=files_module.SCHEMA)
    stamped.attrs["dualrotor_sha256"] = result_digest(stamped)
    stamped.to_netcdf(tagged, engine="h5netcdf")
    for command in (["info", str(tagged)], ["export", str(tagged), "--csv", str(tmp_path / "t.csv")],
                    ["plot", str(tagged), "-o", str(tmp_path)]):
        assert main(command) == 2 and "holds no result" in _one_line_err(capsys)


def test_a_result_without_its_digest_is_refused_unless_inspected(fake_engine, studies, tmp_path, capsys):
    out = tmp_path / "out.h5"
    assert _run(studies[0], "-o", out) == 0
    with h5py.File(out, "r+") as f:  # the digest deleted and a value edited
        del f.attrs["dualrotor_sha256"]
        f["dynamic_load"][0, 0, 0] = 1.0
    with pytest.raises(dj.InputError, match="no SHA-256 digest"):
        dj.load(out)
    capsys.readouterr()
    assert main(["info", str(out)]) == 2 and "cannot be verified" in _one_line_err(capsys)
    assert float(dj.load(out, verify=False).dynamic_load[0, 0, 0]) == 1.0


def test_info_export_and_plot_handle_the_tools_campbell_and_point_files(tmp_path, capsys):
    """A Campbell diagram and an operating point written by their commands: info
    describes them, plot draws their figures (and says what it can plot), export
    tables the Campbell diagram and refuses the point in one line; no traceback."""
    camp, point = tmp_path / "c.h5", tmp_path / "p.h5"
    assert main(["campbell", "--speeds", "0:600:300", "--bearing", "open", "-o", str(camp)]) == 0
    assert main(["point", "--speed", "600", "--speeds", "600:610:10", "--revolutions", "15", "-o", str(point)]) in (0, 1)
    capsys.readouterr()
    for path, kind in ((camp, "Campbell"), (point, "operating-point")):
        assert main(["info", str(path)]) == 0 and kind in capsys.readouterr().out
        assert main(["plot", str(path), "-o", str(tmp_path / "figs")]) == 0 and "plot " in capsys.readouterr().out
        assert main(["plot", str(path), "--var", "F_b"]) == 2 and "draws" in _one_line_err(capsys)
    assert main(["export", str(camp), "--csv", str(tmp_path / "c.csv")]) == 0
    assert main(["export", str(point), "--csv", str(tmp_path / "p.csv")]) == 2 and "operating point" in _one_line_err(capsys)
    assert not (tmp_path / "p.csv").exists()


# -- side files: checked with the output, never written through a link ------------------------
def test_a_symlinked_lock_or_checkpoint_is_refused_and_its_target_untouched(studies, tmp_path, capsys):
    out = tmp_path / "out.h5"
    victim = tmp_path / "victim.txt"
    victim.write_text("precious")
    for side in (lock_path(out), partial_path(out)):
        side.symlink_to(victim)
        assert _run(studies[0], "-o", out) == 2 and "symbolic link" in _one_line_err(capsys)
        side.unlink()
    assert victim.read_text() == "precious" and not out.exists()
    lock_path(out).symlink_to(victim)
    with pytest.raises(dj.InputError, match="symbolic link"):
        OutputLock(out).acquire()
    assert victim.read_text() == "precious"


@pytest.mark.parametrize("output, match", [("", "empty"), ("newdir/", "names a folder"), ("missing/out.h5", "does not exist"),
                                           ("o" * 240 + ".h5", "side files")])
def test_an_output_path_that_cannot_hold_its_side_files_is_refused_before_the_run(output, match, studies, tmp_path,
                                                                                 monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    before = sorted(p.name for p in tmp_path.iterdir())
    assert _run(studies[0], "-o", output) == 2 and match in _one_line_err(capsys)
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_a_checkpoint_deleted_during_the_run_keeps_its_finished_chunks(fake_engine, studies, tmp_path, reference_a,
                                                                     monkeypatch, capsys):
    out = tmp_path / "out.h5"
    monkeypatch.setenv("DUALROTOR_THREADS", "1")
    calls = {"n": 0}

    def chunk(*args, **kw):  # the user deletes the checkpoint after chunk 1, then presses Ctrl-C at chunk 3
        calls["n"] += 1
        if calls["n"] == 2:
            partial_path(out).unlink()
        if calls["n"] == 3:
            raise KeyboardInterrupt
        return fake_chunk(*args, **kw)

    monkeypatch.setattr(executor, "integrate_chunk", chunk)
    assert _run(studies[0], "-o", out) == 130
    assert sorted(read_partial(partial_path(out))["chunks"]) == [0, 1]  # written again whole
    monkeypatch.setattr(executor, "integrate_chunk", fake_chunk)
    capsys.readouterr()
    assert _run(studies[0], "-o", out, "--resume") == 0
    assert "2 of 3 chunk(s) done" in capsys.readouterr().err and _same_data(out, reference_a)


def test_the_rerun_an_interrupted_run_advises_completes_it(fake_engine, studies, tmp_path, reference_a, monkeypatch, capsys):
    a, b = studies
    out = tmp_path / "out.h5"
    assert _run(b, "-o", out) == 0  # another study's result, replaced with --force
    _stop_at_chunk(monkeypatch, 2)
    capsys.readouterr()
    assert _run(a, "-o", out, "--force") == 130
    line = capsys.readouterr().err.strip().splitlines()[-1]
    advice = line.split("`")[1].split()
    assert advice[:2] == ["dualrotor", "run"] and "--resume" in advice
    monkeypatch.setattr(executor, "integrate_chunk", fake_chunk)
    assert _run(*advice[2:]) == 0 and _same_data(out, reference_a)


def test_temporary_files_a_killed_save_left_are_removed_by_the_next_run(fake_engine, studies, tmp_path, reference_a):
    out = tmp_path / "out.h5"
    ours = [tmp_path / ".out.h5.0123abcd.tmp", tmp_path / ".out.h5.partial.4321.tmp"]
    theirs = tmp_path / ".out.h5.x.h5.0123abcd.tmp"  # another output's (out.h5.x.h5) temporary file
    for p in ours + [theirs]:
        p.write_bytes(b"half a file")
    assert _run(studies[0], "-o", out) == 0 and _same_data(out, reference_a)
    assert not any(p.exists() for p in ours) and theirs.exists()


# -- every command that writes a file follows run's rules -------------------------------------
def test_export_campbell_and_point_refuse_existing_files_and_their_inputs(fake_engine, studies, tmp_path, capsys,
                                                                          compiled_programs):
    out, table = tmp_path / "out.h5", tmp_path / "t.csv"
    assert _run(studies[0], "-o", out) == 0
    table.write_text("my notes")
    study_text = studies[0].read_text()
    for command, match in ((["export", str(out), "--csv", str(table)], "exists"),
                           (["export", str(out), "--csv", str(out), "--force"], "is the input"),
                           (["campbell", str(studies[0]), "-o", str(table)], "exists"),
                           (["campbell", str(studies[0]), "-o", str(studies[0]), "--force"], "is the input"),
                           (["point", "--speed", "600", "-o", str(table)], "exists")):
        assert main(command) == 2 and match in _one_line_err(capsys), command
    assert table.read_text() == "my notes" and studies[0].read_text() == study_text and _data(out)
    assert not len(compiled_programs)  # refused before anything compiled
    assert main(["export", str(out), "--csv", str(table), "--force"]) == 0
    assert "dynamic_load [N]" in table.read_text().splitlines()[0]
    assert not list(tmp_path.glob(".*.tmp")) and not lock_path(table).exists()


def test_export_force_on_a_full_disk_keeps_the_old_table(fake_engine, studies, tmp_path, monkeypatch, capsys):
    out, table = tmp_path / "out.h5", tmp_path / "t.csv"
    assert _run(studies[0], "-o", out) == 0
    table.write_text("the old table")

    def full(fd, data):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(files_module.os, "write", full)
    capsys.readouterr()
    assert main(["export", str(out), "--csv", str(table), "--force"]) == 2
    assert "No space left" in _one_line_err(capsys) and table.read_text() == "the old table"
    assert not list(tmp_path.glob(".*.tmp"))


def test_a_file_size_limit_at_the_final_save_is_one_line_and_the_run_resumes(fake_engine, studies, tmp_path, reference_a):
    """The final save hits RLIMIT_FSIZE (a full disk behaves alike): one line, no HDF5
    error, no crash; the checkpoint stays and the advised --resume completes the run."""
    out = tmp_path / "out.h5"
    limit = ("import os, resource, sys; resource.setrlimit(resource.RLIMIT_FSIZE, (32_000, 32_000)); "
             "os.execv(sys.executable, [sys.executable] + sys.argv[1:])")  # the checkpoint fits, the result does not
    cmd = [sys.executable, "-c", limit, os.path.join(ROOT, "tests", "kill_run.py"), "none", "--fake-engine", "--", "run",
           str(studies[0]), "-o", str(out), "--no-progress"]
    limited = subprocess.run(cmd, env={**os.environ, "PYTHONPATH": ROOT}, capture_output=True, text=True, timeout=600)
    assert limited.returncode == 2, limited.stderr[-2000:]
    last = limited.stderr.strip().splitlines()[-1]
    assert last.startswith("dualrotor: error:") and "File too large" in last and "--resume" in last
    assert "Traceback" not in limited.stderr and "HDF5" not in limited.stderr
    assert not out.exists() and partial_path(out).exists() and not list(tmp_path.glob(".*.tmp"))
    assert _run(studies[0], "-o", out, "--resume") == 0 and _same_data(out, reference_a)


def test_failed_members_store_nan_not_zero_loads_or_finite_temperatures(studies, tmp_path, monkeypatch):
    def failing(batch, schedule, config, n_max, threads=None, chunks=1, progress=None):
        out = fake_chunk(batch, schedule, config, n_max, threads, chunks)
        blew = np.asarray(batch.operating.e1) > 3.5e-6  # the members with e1 = 4 and 5 um blow up at the last speed
        out["status"][blew, :, -1] = int(dj.Status.NONFINITE)
        return out

    monkeypatch.setattr(executor, "integrate_chunk", failing)
    out = tmp_path / "out.h5"
    assert _run(studies[0], "-o", out) == 0
    ds = dj.load(out)
    failed = ds.status.values != 0
    assert failed.any() and not failed.all()
    for var in ("dynamic_load", "amplitude_lp", "T_r"):
        assert np.all(np.isnan(ds[var].values[failed])) and np.all(np.isfinite(ds[var].values[~failed])), var


# -- Ctrl-C: one line within seconds, in any phase ---------------------------------------------
def _interrupt(args, *, after_line: str | None = None, delay: float = 0.0, fake: str | None = None):
    """Start the command, press Ctrl-C (after ``delay`` s, or once stderr shows
    ``after_line``) and return ``(exit status, stderr)``."""
    env = {**os.environ, "PYTHONPATH": ROOT, "DUALROTOR_NO_CACHE": "1"}
    if fake:
        cmd = [sys.executable, os.path.join(ROOT, "tests", "kill_run.py"), "none", fake, "--", *args]
    else:
        cmd = [sys.executable, "-m", "dualrotor_jax", *args]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    seen = []
    if after_line:
        for line in proc.stderr:
            seen.append(line)
            if after_line in line:
                break
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=120)  # the stuck worker would take 600 s
    return proc.returncode, "".join(seen) + err


def test_ctrl_c_while_starting_ends_the_command_in_one_line(tmp_path):
    status, err = _interrupt(["info", str(tmp_path / "missing.h5")], delay=1.0)
    assert status in (130, 2) and "Traceback" not in err and len(err.strip().splitlines()) == 1, err


def test_ctrl_c_stops_a_run_whose_worker_thread_is_busy_and_a_rerun_resumes(studies, tmp_path, reference_a):
    out = tmp_path / "out.h5"
    status, err = _interrupt(["run", str(studies[0]), "-o", str(out), "--no-progress"], after_line="integrating",
                             fake="--stuck-engine")
    assert status == 130 and "Traceback" not in err and "Segmentation" not in err, err
    assert err.strip().splitlines()[-1].startswith("dualrotor: interrupted"), err
    assert not out.exists() and not list(tmp_path.glob(".*.tmp"))
    assert _run(studies[0], "-o", out, "--resume") == 0 and _same_data(out, reference_a)  # nothing breaks the rerun
