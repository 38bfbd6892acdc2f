"""The element layers of fmu/src (issue 12): the shared helpers beneath the kinds, the dispatcher above them.

- element_common.h/.c: what an element is and the helpers the kinds share (wrench accumulation, slides, the
  stop force), on body.h and linalg.h alone;
- the kinds (joint, spring, bushing, steering, tyre): each includes the lower layer and its own header only,
  never the dispatcher (element.h), the system (system.h) or another kind, and calls no function those declare;
- element.c, the dispatcher, sits above every kind.

Checked twice: by reading each file's #include lines and the functions it calls, and by compiling each kind's
.c with an include folder that holds only the lower layer and its own header (a kind that needs the dispatcher
does not compile there). Both checks are first shown to catch a kind that uses the dispatcher.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "fmu" / "src"
KINDS = ("joint", "spring", "bushing", "steering", "tyre")
LOWER = ("element_common.h", "body.h", "linalg.h", "curve.h")
ABOVE = ("element.h", "system.h")  # the dispatcher and what includes it

INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"', re.MULTILINE)
DECLARED = re.compile(r"^[A-Za-z_][\w \*]*?\b(kc_\w+)\s*\(", re.MULTILINE)
CALLED = re.compile(r"\b(kc_\w+)\s*\(")


def _strip_comments(text: str) -> str:
    return re.sub(r"/\*.*?\*/|//[^\n]*", " ", text, flags=re.DOTALL)


def _declared(header: str) -> set[str]:
    return set(DECLARED.findall(_strip_comments((SRC / header).read_text())))


def layer_violations(kind: str, sources: dict[str, str]) -> list[str]:
    """What in a kind's files (name -> text: its .c and .h) reaches above the lower layer: an include of the
    dispatcher, the system or another kind, or a call of a function one of them declares."""
    allowed = set(LOWER) | {f"{kind}.h"}
    forbidden_calls: set[str] = set()
    for header in ABOVE + tuple(f"{k}.h" for k in KINDS if k != kind):
        forbidden_calls |= _declared(header)
    forbidden_calls -= _declared("element_common.h")  # declared beneath, whoever also names it
    found = []
    for name, text in sources.items():
        code = _strip_comments(text)
        for inc in INCLUDE.findall(code):
            if inc not in allowed:
                found.append(f"{name} includes {inc}")
        for fn in sorted(set(CALLED.findall(code)) & forbidden_calls):
            found.append(f"{name} calls {fn}")
    return found


def _kind_sources(kind: str) -> dict[str, str]:
    return {f"{kind}.{ext}": (SRC / f"{kind}.{ext}").read_text() for ext in ("c", "h")}


def test_the_reader_catches_a_kind_that_uses_the_dispatcher() -> None:
    sources = _kind_sources("spring")
    sources["spring.c"] = sources["spring.c"].replace('#include "element_common.h"', '#include "element.h"', 1)
    sources["spring.c"] += "\nstatic void f(KcElement *e) { kc_element_commit(e); }\n"
    found = layer_violations("spring", sources)
    assert "spring.c includes element.h" in found and "spring.c calls kc_element_commit" in found, found
    other = _kind_sources("tyre")
    other["tyre.c"] += '\n#include "joint.h"\n'
    assert "tyre.c includes joint.h" in layer_violations("tyre", other)


@pytest.mark.parametrize("kind", KINDS)
def test_each_kind_reads_only_the_layer_beneath(kind: str) -> None:
    assert layer_violations(kind, _kind_sources(kind)) == []


def test_the_lower_layer_stands_on_its_own() -> None:
    for name in ("element_common.h", "element_common.c"):
        incs = INCLUDE.findall(_strip_comments((SRC / name).read_text()))
        assert set(incs) <= {"element_common.h", "body.h", "linalg.h"}, (name, incs)


def test_the_dispatcher_is_above_every_kind() -> None:
    incs = set(INCLUDE.findall(_strip_comments((SRC / "element.c").read_text())))
    assert {f"{k}.h" for k in KINDS} <= incs


def _compile_alone(kind: str, folder: Path, text: str | None = None) -> subprocess.CompletedProcess:
    """gcc -fsyntax-only on a kind's .c copied into a folder that holds only the lower layer and its own header
    (a quoted include is looked for beside the file, then in the C library's folders only)."""
    folder.mkdir(parents=True, exist_ok=True)
    for h in (*LOWER, f"{kind}.h"):
        shutil.copy(SRC / h, folder / h)
    src = folder / f"{kind}.c"
    src.write_text(text if text is not None else (SRC / f"{kind}.c").read_text())
    return subprocess.run(["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-fsyntax-only", str(src)],
                          capture_output=True, text=True)


@pytest.fixture(scope="module")
def gcc() -> None:
    if shutil.which("gcc") is None:
        pytest.fail("gcc was not found on PATH: the layer build needs it")


def test_the_build_catches_a_kind_that_uses_the_dispatcher(gcc, tmp_path: Path) -> None:
    res = _compile_alone("spring", tmp_path / "inc", (SRC / "spring.c").read_text() + '\n#include "element.h"\n')
    assert res.returncode != 0 and "element.h" in res.stderr, res.stderr


@pytest.mark.parametrize("kind", KINDS)
def test_each_kind_compiles_with_only_the_layer_beneath(gcc, kind: str, tmp_path: Path) -> None:
    res = _compile_alone(kind, tmp_path / "inc")
    assert res.returncode == 0, res.stderr
