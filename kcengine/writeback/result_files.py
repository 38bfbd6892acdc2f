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

from kcengine.errors import KcrigError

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
            placed = (final, _aside(final) if final.exists() else None)
            # registered before either file moves: an interrupt between the two moves leaves the old
            # file aside, and restore() must know where it is
            self._placed.append(placed)
            try:
                if placed[1] is not None:
                    os.replace(final, placed[1])
                os.replace(temporary, final)
            except OSError as exc:
                temporary.unlink(missing_ok=True)
                problems.append((final, f"its result file {final} could not be replaced ({exc.strerror or exc})"))
                _put_back(placed)  # an OSError of this rollback leaves it registered, for restore()
                self._placed.remove(placed)
        return problems

    def move(self, folder: Path) -> dict[Path, Path]:
        """The files put in place moved into ``folder`` (a copy's own result folder) and the files they
        had replaced put back; returns final path -> where it went. The files of that name in
        ``folder`` are kept aside in turn, so that :meth:`restore` and :meth:`keep` still hold."""
        moved = {}
        for placed in list(self._placed):
            final, aside = placed
            new = folder / final.name
            # the new place registered before anything moves, the old one dropped only once its file is
            # back: whenever an interrupt comes, each file is where one of the entries says
            there = (new, _aside(new) if new.is_file() else None)
            self._placed.append(there)
            if there[1] is not None:
                os.replace(new, there[1])
            os.replace(final, new)
            if aside is not None:
                os.replace(aside, final)
            self._placed.remove(placed)
            moved[final] = new
        return moved

    def keep(self) -> None:
        """The book was committed: the old files kept aside are deleted."""
        for _, aside in self._placed:
            if aside is not None:
                aside.unlink(missing_ok=True)
        self._placed.clear()
        self._final.clear()

    def restore(self) -> None:
        """The run was abandoned: the files it wrote are deleted, those it replaced put back. Each file is
        tried: one that cannot be put back raises :class:`~kcengine.errors.KcrigError` naming it and where
        it is, once the others are back."""
        for temporary in self._final:
            temporary.unlink(missing_ok=True)
        failed = []
        for placed in reversed(self._placed):
            try:
                _put_back(placed)
            except OSError as exc:
                failed.append(f"{placed[0]} (kept as {placed[1]}: {exc.strerror or exc})")
        self._placed.clear()
        self._final.clear()
        if failed:
            raise KcrigError("the run was abandoned but these result files of the previous run could not be "
                             "put back: " + "; ".join(failed))


def _aside(final: Path) -> Path:
    """Where the file at ``final`` is kept while the run's own stands in its place: a name not taken
    (one left by a run that was killed is never overwritten, nor taken for this run's), so that an
    aside that exists is this run's."""
    aside, k = final.with_name(f".~kcrig.{final.name}.old"), 1
    while aside.exists():
        k += 1
        aside = final.with_name(f".~kcrig.{final.name}.{k}.old")
    return aside


def _put_back(placed: tuple[Path, Path | None]) -> None:
    """Undo one (final path, aside) of :attr:`ResultFiles._placed`, from the files as they are: the
    entry is registered before its files move, so an aside not there yet means the old file has not
    moved (or is back already) and ``final`` still holds it."""
    final, aside = placed
    if aside is None:  # there was no old file: whatever is at final is the run's
        final.unlink(missing_ok=True)
    elif aside.exists():
        final.unlink(missing_ok=True)
        os.replace(aside, final)
