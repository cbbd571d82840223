"""The watch folder's moves (the scans themselves: test_station_cli_watch.py, test_station_crash.py)."""

from __future__ import annotations

import os

from formcheck.station.watcher import _move_unique


def test_a_move_stopped_between_link_and_unlink_is_finished_not_duplicated(tmp_path):
    """Killed after the hard link into done/ and before the source's unlink, the watcher finds the
    file again on its next scan: moving it then leaves one file in done/, not the file and a copy."""
    inbox, done = tmp_path / "inbox", tmp_path / "inbox" / "done"
    inbox.mkdir()
    done.mkdir()
    src = inbox / "A001_P1.png"
    src.write_bytes(b"pixels")
    os.link(src, done / src.name)  # the move, interrupted
    dst = _move_unique(src, done)
    assert dst == done / src.name
    assert not src.exists()
    assert sorted(p.name for p in done.iterdir()) == ["A001_P1.png"]
    assert dst.read_bytes() == b"pixels"


def test_another_file_of_the_same_name_is_kept_beside_it(tmp_path):
    """A new image under a name already done is moved beside the old one, which is never replaced."""
    inbox, done = tmp_path / "inbox", tmp_path / "inbox" / "done"
    inbox.mkdir()
    done.mkdir()
    (done / "A001_P1.png").write_bytes(b"old")
    src = inbox / "A001_P1.png"
    src.write_bytes(b"new")
    dst = _move_unique(src, done, reason="why")
    assert dst.name == "A001_P1-1.png"
    assert (done / "A001_P1.png").read_bytes() == b"old"
    assert dst.read_bytes() == b"new"
    assert (done / "A001_P1-1.png.reason.txt").read_text() == "why\n"
