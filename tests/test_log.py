"""The Rerun and HDF5 writers: files that their own tools accept, written atomically."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
from conftest import installed_executable

from fluidrl.log.hdf5 import read_h5, write_h5
from fluidrl.log.rerun_log import RerunLogger


def _rerun_cli() -> str:
    """The `rerun` executable shipped by rerun-sdk."""
    return installed_executable("rerun")


def test_rerun_recording_verifies(tmp_path: Path) -> None:
    path = tmp_path / "run" / "smoke.rrd"
    ny, nx = 12, 20
    with RerunLogger(path, recording_id="test") as log:
        assert log.tmp_path.exists() and not path.exists()  # only the temporary file while recording
        for step in range(3):
            log.set_step(step, sim_time=0.02 * step)
            log.scalar("rollout/return", float(step))
            speed = np.linspace(0.0, 1.0, ny * nx).reshape(ny, nx)
            speed[0, 0] = np.nan
            log.field("speed", speed)
            log.field("density", np.zeros((ny, nx)), cmap="magma", vmin=0.0, vmax=1.0)
            log.arrows("jets", np.array([[2.5, 0.0]]), np.array([[0.0, 0.5]]), colors=[255, 128, 0])
            log.points("body", np.array([[2.5, 1.5]]), radii=0.1)
            log.lines("body_outline", [np.array([[2.0, 1.0], [3.0, 1.0], [3.0, 2.0]])])
    assert path.exists() and not log.tmp_path.exists()
    assert log.close() == path  # a second close does nothing
    rerun = _rerun_cli()
    verify = subprocess.run([rerun, "rrd", "verify", str(path)], check=False, capture_output=True, text=True, timeout=60)
    # `verify` exits 0 on a file it cannot read at all ("0 files verified"), so count the files too.
    assert verify.returncode == 0 and "1 file verified without error" in verify.stdout + verify.stderr, verify
    printed = subprocess.run([rerun, "rrd", "print", str(path)], check=False, capture_output=True, text=True, timeout=60)
    assert printed.returncode == 0, printed
    for entity in ("/metrics/rollout/return", "/scene/fluid/speed", "/scene/fluid/density", "/scene/jets", "/scene/body"):
        assert f"- {entity} -" in printed.stdout, entity


def test_field_image_has_the_top_of_the_domain_first(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    logged = {}
    log = RerunLogger(tmp_path / "flip.rrd")
    monkeypatch.setattr(log._stream, "log", lambda entity, archetype, **kw: logged.__setitem__(entity, archetype))
    values = np.zeros((4, 3))
    values[0, :] = 1.0  # bottom row of the domain at its maximum
    log.field("speed", values, cmap="gray")
    image = logged["scene/fluid/speed"]
    pixels = np.asarray(image.buffer.as_arrow_array()[0].values).reshape(4, 3, 3)
    assert (pixels[-1] == 255).all() and (pixels[:-1] == 0).all()
    monkeypatch.undo()
    log.close()


def test_rerun_logger_refuses_other_suffixes(tmp_path: Path) -> None:
    with pytest.raises(ValueError, match=r"\.rrd"):
        RerunLogger(tmp_path / "run.h5")


def test_hdf5_round_trip(tmp_path: Path) -> None:
    arrays = {
        "u_face": np.arange(12.0).reshape(3, 4),
        "state/p_cell": np.ones((2, 2), dtype=np.float32),
        "flags": np.array([True, False]),
    }
    attrs = {"step": 7, "dt": 0.02, "scene": "balance", "shape": np.array([3, 4])}
    path = write_h5(tmp_path / "dump.h5", arrays, attrs)
    got_arrays, got_attrs = read_h5(path)
    assert got_arrays.keys() == arrays.keys()
    for name, array in arrays.items():
        np.testing.assert_array_equal(got_arrays[name], array)
        assert got_arrays[name].dtype == array.dtype
    assert got_attrs["step"] == 7 and got_attrs["dt"] == 0.02 and got_attrs["scene"] == "balance"
    np.testing.assert_array_equal(got_attrs["shape"], [3, 4])
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dump.h5"]  # no temporary file left


def test_hdf5_failed_write_keeps_the_old_file(tmp_path: Path) -> None:
    path = write_h5(tmp_path / "dump.h5", {"a": np.zeros(3)}, {})
    with pytest.raises(TypeError):
        write_h5(path, {"a": np.ones(3)}, {"bad": object()})
    np.testing.assert_array_equal(read_h5(path)[0]["a"], np.zeros(3))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dump.h5"]


def test_a_recording_that_did_not_finish_keeps_a_partial_name(tmp_path: Path) -> None:
    """A failed run's recording never takes (nor replaces) the finished name."""
    (tmp_path / "run.rrd").write_bytes(b"a finished run's recording")
    with pytest.raises(RuntimeError), RerunLogger(tmp_path / "run.rrd", recording_id="t") as log:
        log.set_step(0)
        log.scalar("x", 1.0)
        raise RuntimeError("the run failed")
    assert (tmp_path / "run.rrd").read_bytes() == b"a finished run's recording"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["run.partial.rrd", "run.rrd"]


def test_atomic_text_leaves_no_temporary_and_the_usual_mode(tmp_path: Path) -> None:
    from fluidrl.atomic import write_json_atomic

    write_json_atomic(tmp_path / "a.json", {"x": 1})
    assert (tmp_path / "a.json").read_text() == '{\n  "x": 1\n}'
    umask = os.umask(0)
    os.umask(umask)
    assert (tmp_path / "a.json").stat().st_mode & 0o777 == 0o666 & ~umask
    assert [p.name for p in tmp_path.iterdir()] == ["a.json"]


def test_an_atomic_write_that_fails_leaves_the_old_file_and_no_temporary(tmp_path: Path) -> None:
    from fluidrl.atomic import atomic_path, write_text_atomic

    write_text_atomic(tmp_path / "a.png", "old")
    with pytest.raises(RuntimeError), atomic_path(tmp_path / "a.png", keep_suffix=True) as tmp:
        assert tmp.name.startswith(".a.png.") and tmp.name.endswith(".tmp.png")   # the encoder reads the suffix
        tmp.write_text("half")
        raise RuntimeError("the encoder failed")
    assert [p.name for p in tmp_path.iterdir()] == ["a.png"]
    assert (tmp_path / "a.png").read_text() == "old"


def test_stale_temporaries_are_kept_as_partial_or_removed(tmp_path: Path) -> None:
    from fluidrl.log.files import clean_stale_temporaries

    for name in ("play.rrd.tmp", ".play.json.x1.tmp", "fields.h5.tmp", ".play.mp4.x2.tmp.mp4", "episodes/eval_00002.rrd.tmp",
                 "play.json"):
        (tmp_path / name).parent.mkdir(exist_ok=True)
        (tmp_path / name).write_text(name)
    done = clean_stale_temporaries(tmp_path)
    assert len(done) == 5, done
    assert sorted(str(p.relative_to(tmp_path)) for p in tmp_path.rglob("*") if p.is_file()) == [
        "episodes/eval_00002.partial.rrd", "play.json", "play.partial.rrd"]
    assert (tmp_path / "play.partial.rrd").read_text() == "play.rrd.tmp"


def test_a_run_directory_holds_one_run_at_a_time(tmp_path: Path) -> None:
    from fluidrl.log.files import RunDirLock

    assert RunDirLock.held_by_other(tmp_path) is None
    with RunDirLock(tmp_path):
        assert RunDirLock.held_by_other(tmp_path) == os.getpid()
        with pytest.raises(BlockingIOError):
            RunDirLock(tmp_path)
    assert RunDirLock.held_by_other(tmp_path) is None
