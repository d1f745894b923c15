"""Faults of the machine (issue 14): a full disk, a read-only file system, a corrupt chunk.

The full and read-only file systems are small tmpfs mounts made by the test (root with
CAP_SYS_ADMIN, as in the project's containers); where a mount cannot be made the tests are skipped
with the reason. Each checks the exit status (3 for a full disk, resumable; 2 for a read-only
target, refused before computing), the one line on stderr, and that nothing partial is left:
no 0-byte or temporary file, and a durable study continues with ``--resume`` to the statistics
of an uninterrupted run.
"""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest

from srhc_drake.cli.main import main

SMALL = """name: small
n: 2
workspace: {center: [0.0, 0.0], radius: 10.0}
obstacles:
  - {center: [-1.5, 1.6], radius: 0.5}
start: [-3.0, 0.0]
goal: [0.0, 0.0]
goal_tolerance: 0.2
diffusion: {kind: scalar, scale: 0.5}
"""


def _mount(path: Path, options: str) -> None:
    path.mkdir(parents=True, exist_ok=True)
    if shutil.which("mount") is None:
        pytest.skip("no mount command")
    r = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(path)], capture_output=True, text=True
    )
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here ({r.stderr.strip() or 'not permitted'})")


@pytest.fixture
def mounts():
    made = []

    def make(path: Path, options: str) -> Path:
        _mount(path, options)
        made.append(path)
        return path

    yield make
    for p in reversed(made):
        subprocess.run(["umount", "-l", str(p)], capture_output=True)


def _fill(directory: Path) -> None:
    """Fill a file system to the last byte."""
    import os

    fd = os.open(directory / "filler", os.O_WRONLY | os.O_CREAT, 0o644)
    try:
        for size in (65536, 4096, 1):
            try:
                while os.write(fd, b"\0" * size) == size:
                    pass
            except OSError:
                pass
    finally:
        os.close(fd)


def _run(argv, capsys):
    try:
        rc = main(argv)
    except SystemExit as exc:
        rc = exc.code
    err = capsys.readouterr().err
    return rc, err.strip().splitlines()


def _leftovers(directory: Path) -> list[str]:
    return sorted(
        p.name for p in directory.rglob("*") if p.name.startswith(".") or p.stat().st_size == 0
    )


def test_full_disk_exits_3_and_leaves_no_partial_file(tmp_path, mounts, capsys):
    full = mounts(tmp_path / "full", "size=128k")
    _fill(full)
    for argv in (
        ["plan", "paper_fig2", "--json", str(full / "plan.json")],
        ["plan", "paper_fig2", "--png", str(full / "plan.png")],
    ):
        rc, lines = _run(argv, capsys)
        assert rc == 3, lines
        assert len(lines) == 1 and "no space left" in lines[0], lines
        assert not (full / "plan.json").exists() and not (full / "plan.png").exists()
        assert _leftovers(full) == [], _leftovers(full)


def test_full_disk_mid_study_resumes(tmp_path, mounts, capsys):
    """The disk fills part way through a durable study: exit 3, the chunks written so far are
    intact; with space again ``--resume`` finishes with the statistics of an uninterrupted run."""
    scen = tmp_path / "small.yaml"
    scen.write_text(SMALL)
    base = ["montecarlo", str(scen), "--runs", "300", "--chunk", "10", "--no-verdicts", "--quiet"]
    rc, lines = _run([*base, "--json", str(tmp_path / "ref.json")], capsys)
    assert rc == 0, lines
    disk = mounts(tmp_path / "disk", "size=96k")
    study = disk / "study"
    rc, lines = _run([*base, "--out", str(study)], capsys)
    assert rc == 3, lines
    assert len(lines) == 1 and "no space left" in lines[0].lower(), lines
    assert "chunk-" in lines[0], lines  # the file that could not be written (issue 25)
    chunks = sorted((study / "exact").glob("chunk-*.npz"))
    assert 0 < len(chunks) < 30
    assert not list((study / "exact").glob(".chunk-*"))  # no temporary left
    r = subprocess.run(["mount", "-o", "remount,size=16m", str(disk)], capture_output=True)
    if r.returncode != 0:
        pytest.skip("cannot grow the tmpfs")
    rc, lines = _run(
        [*base, "--out", str(study), "--resume", "--json", str(tmp_path / "r.json")], capsys
    )
    assert rc == 0, lines

    def stats(path):
        doc = json.loads(path.read_text())["studies"]["exact"]
        return {k: v for k, v in doc.items() if k not in ("wall_seconds", "engine_seconds")}

    assert stats(tmp_path / "r.json") == stats(tmp_path / "ref.json")


def test_read_only_file_system_is_refused_before_computing(tmp_path, mounts, capsys):
    ro = mounts(tmp_path / "ro", "size=64k,ro")
    for argv, field in (
        (["plan", "paper_fig2", "--json", str(ro / "plan.json")], "--json"),
        (["montecarlo", "paper_fig2", "--out", str(ro / "study")], "--out"),
        (["montecarlo", "paper_fig2", "--png", str(ro / "figs")], "--png"),
    ):
        rc, lines = _run(argv, capsys)
        assert rc == 2, lines
        assert len(lines) == 1 and field in lines[0] and "read-only" in lines[0], lines
    assert list(ro.iterdir()) == []


def test_corrupt_chunk_is_named_and_recomputed_by_the_cli(tmp_path, capsys):
    scen = tmp_path / "small.yaml"
    scen.write_text(SMALL)
    base = ["montecarlo", str(scen), "--runs", "60", "--chunk", "20", "--no-verdicts", "--quiet"]
    rc, _ = _run([*base, "--out", str(tmp_path / "s"), "--json", str(tmp_path / "a.json")], capsys)
    assert rc == 0
    chunk = tmp_path / "s" / "exact" / "chunk-000000000020-000000020.npz"
    chunk.write_bytes(chunk.read_bytes()[:100])
    rc, lines = _run(
        [*base, "--out", str(tmp_path / "s"), "--resume", "--json", str(tmp_path / "b.json")],
        capsys,
    )
    assert rc == 0
    assert any(chunk.name in line and "truncated" in line for line in lines), lines
    a = json.loads((tmp_path / "a.json").read_text())["studies"]["exact"]
    b = json.loads((tmp_path / "b.json").read_text())["studies"]["exact"]
    for key in ("successes", "arrival_time", "energy", "per_domain"):
        assert a[key] == b[key]
