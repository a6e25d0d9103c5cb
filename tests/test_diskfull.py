"""A full disk or an output that cannot be written: one line, exit 1, nothing lost.

The full disk is a real one where the machine lets the tests mount a small tmpfs (as root);
elsewhere those tests are skipped and the injected failure below covers the same path.
"""

import errno
import hashlib
import os
import subprocess
from pathlib import Path

import pytest

from conftest import fin

SMALL = """fin:
  layers:
    - {length: 0.3, angle: 0}
mesh: {far_size: 0.4}
modal: {modes: 2, media: [vacuum]}
dynamic: {duration: 0.5}
"""


def digest(p: Path) -> str:
    return hashlib.sha256(p.read_bytes()).hexdigest()


def one_error_line(r, *words):
    assert r.returncode == 1, (r.returncode, r.stderr)
    assert "Traceback" not in r.stderr and "Segmentation" not in r.stderr, r.stderr
    lines = [line for line in r.stderr.splitlines() if line.startswith("error:")]
    assert len(lines) == 1, r.stderr
    for w in words:
        assert w in lines[0], lines[0]
    return lines[0]


def no_temporary_files(*folders):
    left = [p.name for d in folders for p in Path(d).rglob("*") if ".tmp" in p.name]
    assert left == [], left


@pytest.fixture
def case(tmp_path):
    cfg = tmp_path / "small.yaml"
    cfg.write_text(SMALL)
    return cfg


@pytest.fixture
def small_fs(tmp_path):
    """A 400 kB file system (tmpfs), or a skip where mounting is not allowed."""
    d = tmp_path / "small"
    d.mkdir()
    if os.geteuid() != 0:
        pytest.skip("mounting a small file system needs root")
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=400k", "tmpfs", str(d)], capture_output=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {r.stderr.decode().strip()}")
    yield d
    subprocess.run(["umount", str(d)], check=True)


@pytest.fixture
def earlier(small_fs, case, tmp_path):
    """An earlier result (100 kB) on the small file system."""
    out = small_fs / "keep.h5"
    r = fin("modal", case, "-o", out, "--mesh-dir", tmp_path / "m")
    assert r.returncode == 0, r.stderr
    return out


@pytest.mark.parametrize("command", [
    ["modal", "--medium", "all", "--modes", "8"],            # 590 kB
    ["dynamic", "--save-every", "1"],                        # 1.2 MB
])
def test_full_disk_while_writing_a_result(earlier, case, tmp_path, command):
    before = digest(earlier)
    r = fin(command[0], case, *command[1:], "-o", earlier, "--mesh-dir", tmp_path / "m")
    line = one_error_line(r, str(earlier), "no space left on device", "B needed", "B free")
    assert line.startswith(f"error: {earlier}: no space left on device (")
    assert digest(earlier) == before
    no_temporary_files(earlier.parent)


def test_full_disk_while_exporting(case, small_fs, tmp_path):
    """fin export of a dynamic result (3.6 MB of VTU files) into the small file system."""
    result = tmp_path / "r.h5"
    assert fin("dynamic", case, "--save-every", "1", "-o", result, "--mesh-dir", tmp_path / "m").returncode == 0
    before = digest(result)
    r = fin("export", result, "-o", small_fs / "vtk")
    one_error_line(r, "no space left on device", str(small_fs / "vtk"))
    assert digest(result) == before
    no_temporary_files(small_fs)


def test_full_disk_while_writing_a_report(case, small_fs, tmp_path):
    result = tmp_path / "r.h5"
    assert fin("modal", case, "--medium", "water", "-o", result, "--mesh-dir", tmp_path / "m").returncode == 0
    assert fin("dynamic", case, "-o", result, "--mesh-dir", tmp_path / "m").returncode == 0
    (small_fs / "rep").mkdir()
    earlier_readme = small_fs / "rep" / "README.md"
    earlier_readme.write_text("an earlier report\n")
    (small_fs / "fill").write_bytes(b"\0" * 350_000)        # leave ~50 kB: less than one figure
    r = fin("report", result, "-o", small_fs / "rep")
    one_error_line(r, "no space left on device", str(small_fs / "rep"))
    assert earlier_readme.read_text() == "an earlier report\n"
    no_temporary_files(small_fs)


def test_full_disk_while_writing_a_mesh(case, small_fs):
    (small_fs / "fill").write_bytes(b"\0" * 380_000)        # the mesh is 65 kB
    r = fin("mesh", case, "--mesh-dir", small_fs / "m")
    one_error_line(r, str(small_fs / "m" / "small.msh"), "no space left on device")
    assert not (small_fs / "m" / "small.msh").exists() and not (small_fs / "m" / "small.key").exists()
    no_temporary_files(small_fs)


def test_injected_full_disk_keeps_the_earlier_result(case, tmp_path, monkeypatch):
    """The same path where no file system can be mounted: the result's single write to disk
    (`files.write_bytes`) fails with ENOSPC after writing part of the file."""
    from typer.testing import CliRunner

    from fincli import files
    from fincli.cli import app

    out = tmp_path / "keep.h5"
    args = ["modal", str(case), "-o", str(out), "--mesh-dir", str(tmp_path / "m"), "--medium", "all"]
    assert CliRunner().invoke(app, args).exit_code == 0     # also stores the mesh and its ordering
    before = digest(out)

    def full(fd):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(files.os, "fsync", full)
    r = CliRunner().invoke(app, args + ["--modes", "8"])
    assert r.exit_code == 1
    lines = [line for line in r.output.splitlines() if line.startswith("error:")]
    assert len(lines) == 1 and "Traceback" not in r.output
    assert lines[0].startswith(f"error: {out}: no space left on device (") and "B needed" in lines[0]
    assert digest(out) == before
    no_temporary_files(tmp_path)


@pytest.mark.parametrize("command", [["modal"], ["dynamic"]])
def test_unwritable_output_is_found_before_meshing(case, tmp_path, command):
    r = fin(*command, case, "-o", "/proc/forbidden.h5", "--mesh-dir", tmp_path / "m")
    one_error_line(r, "/proc/forbidden.h5")
    assert not (tmp_path / "m").exists()                      # nothing was meshed
    assert "meshing" not in r.stderr


def test_unwritable_export_and_report_folders(case, tmp_path):
    result = tmp_path / "r.h5"
    assert fin("modal", case, "-o", result, "--mesh-dir", tmp_path / "m").returncode == 0
    one_error_line(fin("export", result, "-o", "/proc/vtk"), "/proc/vtk")
    one_error_line(fin("report", result, "-o", "/proc/rep"), "/proc/rep")


def test_size_estimate_warns_before_the_solve(earlier, case, tmp_path):
    r = fin("dynamic", case, "--save-every", "1", "-o", earlier, "--mesh-dir", tmp_path / "m")
    warn = [line for line in r.stderr.splitlines() if line.startswith("warning:")]
    assert any("is free" in w and str(earlier) in w for w in warn), r.stderr
    # the warning comes before the work, the error after it
    assert r.stderr.index("warning:") < r.stderr.index("building the reduced model")
