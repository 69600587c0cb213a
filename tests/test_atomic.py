"""railvti.atomic: a file or folder is replaced whole or not at all."""

import pytest

from railvti.atomic import atomic_file, replace_folder, restore_folder


def test_a_file_is_replaced_only_once_written_whole(tmp_path):
    path = tmp_path / "table.csv"
    path.write_text("old\n")
    with pytest.raises(RuntimeError), atomic_file(path) as fh:
        fh.write("half of the new")
        raise RuntimeError("killed while writing")
    assert path.read_text() == "old\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["table.csv"]  # no temporary left
    with atomic_file(path, "wb") as fh:
        fh.write(b"new\n")
        assert path.read_text() == "old\n"  # a reader sees the old file until the end
    assert path.read_bytes() == b"new\n"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["table.csv"]
    with pytest.raises(ValueError, match="mode"), atomic_file(path, "a"):
        pass


def test_a_folder_is_replaced_and_a_cut_swap_is_finished(tmp_path):
    final, new, aside = tmp_path / "case", tmp_path / ".case.tmp", tmp_path / ".case.old"
    final.mkdir()
    (final / "a").write_text("old")
    new.mkdir()
    (new / "a").write_text("new")
    replace_folder(new, final, aside)
    assert (final / "a").read_text() == "new" and not new.exists() and not aside.exists()
    # a kill between the two renames: the old folder, complete, is put back
    final.rename(aside)
    restore_folder(final, aside)
    assert (final / "a").read_text() == "new" and not aside.exists()
    # a kill after the second: the stale old folder goes
    aside.mkdir()
    restore_folder(final, aside)
    assert (final / "a").read_text() == "new" and not aside.exists()
    # a new folder that cannot be renamed in: the old one stays in place
    with pytest.raises(OSError):
        replace_folder(tmp_path / "missing", final, aside)
    assert (final / "a").read_text() == "new" and not aside.exists()
