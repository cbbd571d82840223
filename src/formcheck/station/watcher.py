"""Watching a folder: the images a camera drops into it, inspected through the intake
(:class:`~formcheck.station.intake.Intake`), then moved to ``done/`` or, with a ``.reason.txt``,
to ``rejected/``; a file still being written, or one the database or disk could not take, waits
for the next scan."""

from __future__ import annotations

import os
import threading
import time
from dataclasses import dataclass
from pathlib import Path

from sqlalchemy.exc import SQLAlchemyError

from .core import FormcheckError, StationError
from .errors import TooLarge
from .intake import IMAGE_SUFFIXES, Intake
from .store import write_durable

__all__ = ["Watcher", "WatchEvent"]

_SKIP_SUFFIXES = (".tmp", ".part", ".partial", ".crdownload", "~")


@dataclass(frozen=True)
class WatchEvent:
    """What a scan did with one file: ``recorded``, ``duplicate``, ``rejected``, ``waiting`` or ``error``."""

    name: str
    status: str
    inspection_id: int | None = None
    verdict: str | None = None
    message: str | None = None


class Watcher:
    """Inspects the images a camera drops into a folder.

    Parameters
    ----------
    intake : Intake
    folder : Path
    settle_s : float
        A file is read once it has not been modified for this long (a file still being written is not).
    wall : callable
        The clock compared with the files' modification times (tests pass their own).
    """

    def __init__(self, intake: Intake, folder, settle_s: float = 1.0, wall=time.time):
        self.intake, self.folder, self.settle_s, self.wall = intake, Path(folder), settle_s, wall
        if not self.folder.is_dir():
            raise StationError(f"watch folder not found: {self.folder}")

    def candidates(self) -> list[Path]:
        """The image files in the folder (not hidden, not temporary), oldest first."""
        out = []
        for p in self.folder.iterdir():
            n = p.name.lower()
            if n.startswith(".") or n.endswith(_SKIP_SUFFIXES) or not n.endswith(IMAGE_SUFFIXES):
                continue
            if p.is_file() and not p.is_symlink():
                out.append(p)
        return sorted(out, key=lambda p: (p.stat().st_mtime_ns, p.name))

    def scan_once(self) -> list[WatchEvent]:
        """One pass over the folder."""
        return [self._one(p) for p in self.candidates()]

    def _one(self, p: Path) -> WatchEvent:
        try:
            st = p.stat()
        except FileNotFoundError:
            return WatchEvent(p.name, "waiting", message="gone")
        if self.wall() - st.st_mtime < self.settle_s:
            return WatchEvent(p.name, "waiting", message="still being written")
        limit = self.intake.config.intake.max_upload_bytes
        try:
            if st.st_size > limit:
                raise TooLarge(f"image is {st.st_size} bytes, over the limit of {limit} bytes")
            data = p.read_bytes()
            row, created = self.intake.process(data, p.name, {}, "watch")
        except FormcheckError as exc:
            _move_unique(p, self.folder / "rejected", reason=str(exc))
            return WatchEvent(p.name, "rejected", message=str(exc))
        except (SQLAlchemyError, OSError) as exc:  # the database or the disk: the file stays, retried next scan
            return WatchEvent(p.name, "error", message=" ".join(str(exc).split())[:200])
        _move_unique(p, self.folder / "done")
        return WatchEvent(p.name, "recorded" if created else "duplicate", row.id, row.verdict)

    def run(
        self, interval: float = 1.0, stop: threading.Event | None = None, on_event=None, max_scans: int | None = None
    ) -> None:
        """Scan every ``interval`` seconds until ``stop`` is set (or ``max_scans`` scans were made)."""
        stop = stop or threading.Event()
        scans = 0
        while not stop.is_set():
            for ev in self.scan_once():
                if on_event is not None:
                    on_event(ev)
            scans += 1
            if max_scans is not None and scans >= max_scans:
                return
            stop.wait(interval)


def _move_unique(src: Path, folder: Path, reason: str | None = None) -> Path:
    """Move a file into ``folder`` under its name, or ``name-1``, ``name-2``, ...: never over a file.

    A move is a hard link, then the unlink of the source. A watcher stopped between the two leaves
    the file in both places, as one file: the next move of it only finishes that one (a copy of it
    in the folder would be a duplicate)."""
    folder.mkdir(exist_ok=True)
    for k in range(10_000):
        dst = folder / (src.name if k == 0 else f"{src.stem}-{k}{src.suffix}")
        try:
            os.link(src, dst)
        except FileExistsError:
            if not os.path.samefile(src, dst):  # another file of that name
                continue
        os.unlink(src)
        if reason is not None:
            write_durable(dst.with_name(dst.name + ".reason.txt"), (reason + "\n").encode())
        return dst
    raise StationError(f"cannot move {src.name}: too many files of that name in {folder}")
