#!/usr/bin/env python3
"""Renders chosen sheets of a workbook to PNG with LibreOffice headless (the pictures of docs/excel-guide.md,
and the rendering tests).

Usage::

    python tools/render_workbook.py BOOK.xlsx OUTDIR [--sheets NAME|NAME!A1:K40 ...] [--pages N] [--dpi D]

Each chosen sheet is printed on its own (a copy of the book with the other sheets hidden and, when a
range is given, that range as the sheet's print area), as its page set-up says, to a PDF by
``soffice --headless --convert-to pdf``; ``pdftoppm`` turns the first ``--pages`` pages (default 1)
into ``OUTDIR/<sheet>-<page>.png`` at ``--dpi`` (default 60). No ``--sheets``: every sheet. The book
itself is only read.

LibreOffice runs with a private profile (``-env:UserInstallation``) per call, so that renderings
running at the same time do not share one, and is stopped after ``--timeout`` seconds (default 120)
with a clear error. LibreOffice loads the whole book for each sheet (hidden sheets too, as charts
refer to them): a few seconds for a small book, about 15 s a sheet for one holding three tests'
channel sheets. Exit status 0 on success, 1 with the reason on failure.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from lxml import etree

_NS_MAIN = "http://schemas.openxmlformats.org/spreadsheetml/2006/main"
_WORKBOOK_PART = "xl/workbook.xml"
TIMEOUT_S = 120.0


class RenderError(RuntimeError):
    """LibreOffice or pdftoppm is missing, failed or timed out, or a chosen sheet does not exist."""


@dataclass(frozen=True)
class SheetChoice:
    """A sheet to render, and optionally the range of it to print (``A1:K40``)."""

    name: str
    cells: str = ""

    @classmethod
    def parse(cls, text: str) -> SheetChoice:
        """``NAME`` or ``NAME!A1:K40`` (the last ``!`` splits, so a name may hold one)."""
        name, bang, cells = text.rpartition("!")
        if bang and re.fullmatch(r"\$?[A-Za-z]{1,3}\$?\d+:\$?[A-Za-z]{1,3}\$?\d+", cells):
            return cls(name.strip("'"), cells.replace("$", "").upper())
        return cls(text)


def soffice_convert(book: Path, outdir: Path, target: str, *, timeout: float = TIMEOUT_S) -> Path:
    """``book`` converted by LibreOffice to ``target`` (``pdf``, ``xlsx``, ``ods``, or a filter
    spec such as ``pdf:calc_pdf_Export``) in ``outdir``; the path of the file written.

    A private profile in a temporary folder serves this one call; LibreOffice is killed (its whole
    process group) when it takes longer than ``timeout`` seconds.
    """
    soffice = shutil.which("soffice") or shutil.which("libreoffice")
    if soffice is None:
        raise RenderError("LibreOffice (soffice) is not installed: scripts/bootstrap.sh installs libreoffice-calc-nogui")
    outdir.mkdir(parents=True, exist_ok=True)
    extension = target.split(":", 1)[0]
    produced = outdir / f"{book.stem}.{extension}"
    if produced.resolve() == book.resolve():
        raise RenderError(f"converting {book} to {extension} in its own folder would overwrite it")
    # LibreOffice would overwrite it anyway; gone first, an old file cannot pass for a new one
    produced.unlink(missing_ok=True)
    with tempfile.TemporaryDirectory(prefix="kcrig-soffice-") as profile:
        command = [
            soffice,
            f"-env:UserInstallation={Path(profile).as_uri()}",
            "--headless",
            "--norestore",
            "--nologo",
            "--convert-to",
            target,
            "--outdir",
            str(outdir),
            str(book),
        ]
        # its own session, so that a timeout ends soffice.bin too, not only the launcher script
        process = subprocess.Popen(
            command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True
        )
        try:
            out, err = process.communicate(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(process.pid, signal.SIGKILL)
            process.communicate()
            raise RenderError(f"LibreOffice took longer than {timeout:g} s to convert {book} to {target}") from None
    if process.returncode != 0 or not produced.is_file():
        raise RenderError(
            f"LibreOffice could not convert {book} to {target} (exit status {process.returncode}): "
            f"{(err or out).strip() or 'no output file and no message'}"
        )
    return produced


def pdf_to_png(pdf: Path, prefix: Path, *, pages: int, dpi: int, timeout: float = TIMEOUT_S) -> list[Path]:
    """The first ``pages`` pages of ``pdf`` as ``<prefix>-<k>.png`` (k from 1), by pdftoppm."""
    pdftoppm = shutil.which("pdftoppm")
    if pdftoppm is None:
        raise RenderError("pdftoppm is not installed: scripts/bootstrap.sh installs poppler-utils")
    work = Path(tempfile.mkdtemp(prefix="kcrig-pdftoppm-", dir=prefix.parent))
    try:
        command = [pdftoppm, "-png", "-r", str(dpi), "-f", "1", "-l", str(pages), str(pdf), str(work / "page")]
        try:
            done = subprocess.run(command, capture_output=True, text=True, timeout=timeout)
        except subprocess.TimeoutExpired:
            raise RenderError(f"pdftoppm took longer than {timeout:g} s on {pdf}") from None
        if done.returncode != 0:
            raise RenderError(f"pdftoppm failed on {pdf} (exit status {done.returncode}): {done.stderr.strip()}")
        # pdftoppm pads the page number to the width of the page count; sort by the number itself
        found = sorted(work.glob("page-*.png"), key=lambda p: int(p.stem.rsplit("-", 1)[1]))
        written = []
        for k, page in enumerate(found, start=1):
            target = prefix.with_name(f"{prefix.name}-{k}.png")
            os.replace(page, target)
            written.append(target)
        return written
    finally:
        shutil.rmtree(work, ignore_errors=True)


def sheet_names(book: Path) -> list[str]:
    """The book's sheets in tab order, from its workbook part."""
    with zipfile.ZipFile(book) as archive:
        root = etree.fromstring(archive.read(_WORKBOOK_PART))
    return [sheet.get("name") for sheet in root.iter(f"{{{_NS_MAIN}}}sheet")]


def single_sheet_copy(book: Path, choice: SheetChoice, target: Path) -> None:
    """A copy of ``book`` at ``target`` that prints only ``choice``: the other sheets hidden, the
    chosen one active (and its print area ``choice.cells`` if given). Every other part is copied
    byte for byte."""
    with zipfile.ZipFile(book) as source:
        root = etree.fromstring(source.read(_WORKBOOK_PART))
        sheets = list(root.iter(f"{{{_NS_MAIN}}}sheet"))
        names = [s.get("name") for s in sheets]
        if choice.name not in names:
            raise RenderError(f"{book.name} has no sheet {choice.name!r}; its sheets: {', '.join(names)}")
        index = names.index(choice.name)
        for k, sheet in enumerate(sheets):
            if k == index:
                sheet.attrib.pop("state", None)
            else:
                sheet.set("state", "hidden")
        for view in root.iter(f"{{{_NS_MAIN}}}workbookView"):
            view.set("activeTab", str(index))
            view.set("firstSheet", str(index))
        if choice.cells:
            _set_print_area(root, index, choice)
        with zipfile.ZipFile(target, "w", zipfile.ZIP_DEFLATED) as copy:
            for item in source.infolist():
                if item.filename == _WORKBOOK_PART:
                    copy.writestr(item, etree.tostring(root, xml_declaration=True, encoding="UTF-8", standalone=True))
                else:
                    copy.writestr(item, source.read(item.filename))


def _set_print_area(root: etree._Element, index: int, choice: SheetChoice) -> None:
    names = root.find(f"{{{_NS_MAIN}}}definedNames")
    if names is None:
        # CT_Workbook: definedNames comes after sheets (and functionGroups/externalReferences)
        names = etree.Element(f"{{{_NS_MAIN}}}definedNames")
        root.find(f"{{{_NS_MAIN}}}sheets").addnext(names)
    for name in list(names):
        if name.get("name") == "_xlnm.Print_Area" and name.get("localSheetId") == str(index):
            names.remove(name)
    first, last = choice.cells.split(":")
    quoted = choice.name.replace("'", "''")
    area = etree.SubElement(names, f"{{{_NS_MAIN}}}definedName", name="_xlnm.Print_Area", localSheetId=str(index))
    area.text = f"'{quoted}'!{_absolute(first)}:{_absolute(last)}"


def _absolute(cell: str) -> str:
    letters, digits = re.fullmatch(r"([A-Z]+)(\d+)", cell).groups()
    return f"${letters}${digits}"


def render(
    book: Path,
    outdir: Path,
    sheets: Sequence[SheetChoice] = (),
    *,
    pages: int = 1,
    dpi: int = 60,
    timeout: float = TIMEOUT_S,
) -> dict[str, list[Path]]:
    """Each chosen sheet (every sheet if none) rendered to PNG in ``outdir``: sheet name -> pages."""
    book = Path(book)
    if not book.is_file():
        raise RenderError(f"no workbook at {book}")
    outdir.mkdir(parents=True, exist_ok=True)
    chosen = list(sheets) or [SheetChoice(name) for name in sheet_names(book)]
    rendered: dict[str, list[Path]] = {}
    with tempfile.TemporaryDirectory(prefix="kcrig-render-") as work:
        for k, choice in enumerate(chosen):
            copy = Path(work) / f"sheet{k}.xlsx"
            single_sheet_copy(book, choice, copy)
            pdf = soffice_convert(copy, Path(work), "pdf", timeout=timeout)
            prefix = outdir / _file_stem(choice.name)
            rendered[choice.name] = pdf_to_png(pdf, prefix, pages=pages, dpi=dpi, timeout=timeout)
    return rendered


def _file_stem(sheet: str) -> str:
    return re.sub(r"[^A-Za-z0-9._-]+", "_", sheet).strip("_") or "sheet"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("book", type=Path, help="the .xlsx workbook to render")
    ap.add_argument("outdir", type=Path, help="folder for the PNG files")
    ap.add_argument("--sheets", nargs="+", default=[], metavar="SHEET", help="NAME or NAME!A1:K40 (default: all)")
    ap.add_argument("--pages", type=int, default=1, help="pages per sheet to keep (default 1)")
    ap.add_argument("--dpi", type=int, default=60, help="resolution of the PNG files (default 60)")
    ap.add_argument("--timeout", type=float, default=TIMEOUT_S, help="seconds per LibreOffice call (default 120)")
    args = ap.parse_args(argv)
    if args.pages < 1 or args.dpi < 1:
        ap.error("--pages and --dpi must be at least 1")
    try:
        done = render(
            args.book,
            args.outdir,
            [SheetChoice.parse(text) for text in args.sheets],
            pages=args.pages,
            dpi=args.dpi,
            timeout=args.timeout,
        )
    except (RenderError, OSError, zipfile.BadZipFile) as exc:
        print(f"render_workbook: {exc}", file=sys.stderr)
        return 1
    for sheet, files in done.items():
        print(f"{sheet}: " + ", ".join(str(f) for f in files))
    return 0


if __name__ == "__main__":
    sys.exit(main())
