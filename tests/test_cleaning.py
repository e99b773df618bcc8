"""Cleaning touches only mjrotor's own temporaries: the user's files in --out (and behind a
symlinked recordings/) survive a run and a sweep; a link is never followed; a live writer's file
(locked) and a fresh one stay; a killed writer's is removed."""

from __future__ import annotations

import os
import time
from pathlib import Path

import pytest

from mjrotor.cli import run as run_cli
from mjrotor.sweep import run_sweep
from mjrotor.util.atomic import atomic_path, clean_stale_temporaries, is_temporary_name

USER_FILES = (".draft.part", ".notes.part", ".thesis.docx.part", ".report.20261231.part", ".a.rrd.abcdefgh.part")


def make_old(path: Path) -> None:
    old = time.time() - 3600
    os.utime(path, (old, old), follow_symlinks=False)


def user_files(folder: Path) -> dict[Path, bytes]:
    folder.mkdir(parents=True, exist_ok=True)
    out = {}
    for name in USER_FILES:
        p = folder / name
        p.write_bytes(f"the user's {name}".encode())
        make_old(p)
        out[p] = p.read_bytes()
    return out


def killed_writers_file(folder: Path, name: str = "x.rrd") -> Path:
    """What atomic_path leaves when its writer is killed (SIGKILL: no finally runs)."""
    folder.mkdir(parents=True, exist_ok=True)
    p = folder / f".{name}.mjrotor-k1ll3d_x.part"
    p.write_bytes(b"half a file")
    make_old(p)
    return p


def test_the_name_pattern_is_exact(tmp_path):
    with atomic_path(tmp_path / "a.rrd") as tmp:
        assert is_temporary_name(tmp.name), tmp.name
    for name in USER_FILES + (".x.rrd.mjrotor-short.part", "x.rrd.mjrotor-abcdefgh.part", ".x.mjrotor-abcdefgh.partx"):
        assert not is_temporary_name(name), name


def test_clean_removes_only_stale_unlocked_own_regular_files(tmp_path):
    mine = user_files(tmp_path)
    dead = killed_writers_file(tmp_path)
    fresh = killed_writers_file(tmp_path, "fresh.rrd")
    os.utime(fresh)  # just written: could be a writer that has not locked it yet
    target = tmp_path / "precious.txt"
    target.write_text("keep")
    link = tmp_path / ".y.rrd.mjrotor-l1nk3d_x.part"
    link.symlink_to(target)
    make_old(link)
    other = killed_writers_file(tmp_path, "others.rrd")
    os.chown(other, 65534, -1)  # another user's
    make_old(other)
    assert clean_stale_temporaries(tmp_path) == [dead]
    assert all(p.read_bytes() == data for p, data in mine.items())
    assert fresh.exists() and link.is_symlink() and target.read_text() == "keep" and other.exists()


def test_clean_never_goes_through_a_symlinked_folder(tmp_path):
    real = tmp_path / "elsewhere"
    dead = killed_writers_file(real)
    (tmp_path / "recordings").symlink_to(real)
    assert clean_stale_temporaries(tmp_path / "recordings") == [] and dead.exists()


def test_a_run_keeps_the_users_part_files(tmp_path, capsys):
    out = tmp_path / "out"
    mine = user_files(out)
    dead = killed_writers_file(out)
    code = run_cli.main(["x4", "--scenario", "hover", "--duration", "0.05", "--no-crosscheck", "--out", str(out)])
    err = capsys.readouterr().err
    assert code == 0, err
    assert all(p.read_bytes() == data for p, data in mine.items())
    assert not dead.exists() and "removed 1 temporary file(s) that killed runs left" in err
    assert (out / "x4_hover.rrd").is_file()


def test_a_sweep_keeps_the_users_part_files_behind_a_symlinked_recordings(tmp_path):
    out = tmp_path / "sweep"
    mine = user_files(out)
    elsewhere = tmp_path / "big_disk"
    mine.update(user_files(elsewhere))
    behind = killed_writers_file(elsewhere)  # not ours to clean: the folder is reached through a link
    out.mkdir(exist_ok=True)
    (out / "recordings").symlink_to(elsewhere)
    mine.update(user_files(out / "parts"))
    dead = killed_writers_file(out / "parts", "part-x.parquet")
    spec = tmp_path / "s.yaml"
    spec.write_text("airframes: [x4]\nscenarios: [{name: hover, duration: 0.05}]\ncrosscheck: false\n")
    report = run_sweep(spec, out, jobs=1, record="all", progress=False, plot=False)
    assert report.ran == 1
    assert all(p.read_bytes() == data for p, data in mine.items())
    assert behind.exists() and not dead.exists()
    assert len(list(elsewhere.glob("*.rrd"))) == 1  # the recording went through the link, as asked


@pytest.mark.parametrize("where", ["out", "parts"])
def test_a_live_sweep_writers_temporary_is_kept(tmp_path, where):
    from mjrotor.sweep.results import ResultStore

    folder = tmp_path if where == "out" else tmp_path / "parts"
    folder.mkdir(exist_ok=True)
    with atomic_path(folder / "y.parquet") as tmp:
        tmp.write_bytes(b"being written")
        make_old(tmp)
        with ResultStore(tmp_path):
            assert tmp.exists()
