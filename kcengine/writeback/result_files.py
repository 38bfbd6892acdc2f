"""A write-back's result files, put in place with the workbook (issue 10: the book's Result file cells
and the files agree after a success, a failure and an interrupt).

The writers (the serial run's thread, :mod:`.file_writer`; the pool's workers) write each test's
file under the temporary name :func:`result_file_paths` gives; :class:`ResultFiles` moves the files
over their final names just before the workbook is written, and keeps or restores them by how that
ends. Only the flow's commit and abandon handling calls :meth:`ResultFiles.place`, :meth:`~ResultFiles.keep`
and :meth:`~ResultFiles.restore`.
"""

from __future__ import annotations

import os
from pathlib import Path

__all__ = ["ResultFiles", "result_file_paths"]


def result_file_paths(folder: Path, test_no: str, result_format: str) -> tuple[Path, Path]:
    """(final, temporary) path of a test's result file in ``folder``: the writers (a thread, a worker)
    write the temporary one, which keeps the format's suffix; :meth:`ResultFiles.place` puts it in
    place when the run's book is about to be committed."""
    name = f"test_{test_no}.{result_format}"
    return folder / name, folder / f".~kcrig.{name}"


class ResultFiles:
    """A run's result files, written under temporary names and put in place with the book, so that the
    book's Result file cells and the files agree whatever happens to the run.

    :meth:`place` (just before the book is committed) moves each written file over its final name,
    the file it replaces kept aside; :meth:`keep` (the book committed) deletes what was kept aside;
    :meth:`restore` (the run abandoned: an error of the run, an interrupt, a book that could not be
    written) deletes the new files and puts the old ones back.
    """

    def __init__(self) -> None:
        self._final: dict[Path, Path] = {}
        """temporary path -> final path, of every file the run may write."""
        self._placed: list[tuple[Path, Path | None]] = []
        """(final path, the old file kept aside or None), of the files put in place."""

    def add(self, final: Path, temporary: Path) -> Path:
        """Register a test's file; returns the path its writer is to write (``temporary``)."""
        self._final[temporary] = final
        return temporary

    def final(self, written: Path) -> Path:
        """The final name of a file written (a path not registered is its own final name)."""
        return self._final.get(Path(written), Path(written))

    def place(self) -> list[tuple[Path, str]]:
        """Move the files written over their final names; returns (final path, why not) of those that
        could not be (each left as it was)."""
        problems = []
        for temporary, final in self._final.items():
            if not temporary.exists():
                continue
            if final.exists() and not final.is_file():  # a folder of that name: never moved away
                temporary.unlink(missing_ok=True)
                problems.append((final, f"its result file {final} is not a file (a folder?); move it away"))
                continue
            aside = final.with_name(f".~kcrig.{final.name}.old") if final.exists() else None
            try:
                if aside is not None:
                    os.replace(final, aside)
                try:
                    os.replace(temporary, final)
                except OSError:
                    if aside is not None:
                        os.replace(aside, final)
                    raise
            except OSError as exc:
                temporary.unlink(missing_ok=True)
                problems.append((final, f"its result file {final} could not be replaced ({exc.strerror or exc})"))
                continue
            self._placed.append((final, aside))
        return problems

    def move(self, folder: Path) -> dict[Path, Path]:
        """The files put in place moved into ``folder`` (a copy's own result folder) and the files they
        had replaced put back; returns final path -> where it went. The files of that name in
        ``folder`` are kept aside in turn, so that :meth:`restore` and :meth:`keep` still hold."""
        moved, placed = {}, []
        for final, aside in self._placed:
            new = folder / final.name
            kept = new.with_name(f".~kcrig.{new.name}.old") if new.is_file() else None
            if kept is not None:
                os.replace(new, kept)
            os.replace(final, new)
            if aside is not None:
                os.replace(aside, final)
            moved[final] = new
            placed.append((new, kept))
        self._placed = placed
        return moved

    def keep(self) -> None:
        """The book was committed: the old files kept aside are deleted."""
        for _, aside in self._placed:
            if aside is not None:
                aside.unlink(missing_ok=True)
        self._placed.clear()
        self._final.clear()

    def restore(self) -> None:
        """The run was abandoned: the files it wrote are deleted, those it replaced put back."""
        for temporary in self._final:
            temporary.unlink(missing_ok=True)
        for final, aside in reversed(self._placed):
            final.unlink(missing_ok=True)
            if aside is not None:
                os.replace(aside, final)
        self._placed.clear()
        self._final.clear()
