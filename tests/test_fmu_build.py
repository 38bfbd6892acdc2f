"""fmu/build.py and fmu/tools/gen_variables.py: what the GUID covers, and who can read the built FMU.

- The GUID (modelDescription.xml, the binary's KC_MODEL_GUID, every serialized FMU state) is derived
  from the two tables and from every file that goes into the binary: changing one byte of any model
  source, header, generator or table changes it; where the tree is checked out does not.
- A shared install is read by other users: the .fmu is 0644, and its entries carry Unix modes (files
  0644, binaries 0755, a folder entry 0755 for every folder) so that extracting it does not produce
  files or folders only their owner can read.
"""

from __future__ import annotations

import importlib.util
import shutil
import stat
import sys
import zipfile
from pathlib import Path
from types import ModuleType

import pytest
from fmpy import read_model_description

from tests.conftest import require_built
from tests.fmu_harness import FMU_PATH

ROOT = Path(__file__).resolve().parents[1]
EMPTY_FMU = ROOT / "fmu" / "build" / "VirtualKCRigEmpty.fmu"


def _gen_variables() -> ModuleType:
    spec = importlib.util.spec_from_file_location("gen_variables", ROOT / "fmu" / "tools" / "gen_variables.py")
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    sys.modules["gen_variables"] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def copy(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    """A copy of everything the GUID is made of, somewhere else."""
    out = tmp_path_factory.mktemp("guid")
    shutil.copytree(ROOT / "fmu" / "src", out / "src")
    for path in (ROOT / "fmu" / "variables.csv", ROOT / "kcengine" / "data" / "vehicle_schema.csv",
                 ROOT / "fmu" / "tools" / "gen_variables.py", ROOT / "fmu" / "tools" / "gen_vehicle_schema.py"):
        shutil.copyfile(path, out / path.name)
    return {"dir": out, "variables": out / "variables.csv", "schema": out / "vehicle_schema.csv"}


def _guid(gen: ModuleType, copy: dict[str, Path]) -> str:
    sources = sorted(p for p in (copy["dir"] / "src").iterdir() if p.suffix in (".c", ".h"))
    sources += [copy["dir"] / "gen_variables.py", copy["dir"] / "gen_vehicle_schema.py"]
    return gen.model_guid(copy["variables"], copy["schema"], sources)


def test_the_built_fmu_carries_the_guid_of_its_sources(copy: dict[str, Path]) -> None:
    gen = _gen_variables()
    fmu = require_built(FMU_PATH, ".venv/bin/python fmu/build.py")
    guid = gen.model_guid(gen.DEFAULT_VARIABLES_CSV, gen.DEFAULT_VEHICLE_SCHEMA_CSV)
    assert read_model_description(str(fmu)).guid == guid
    assert f'#define KC_MODEL_GUID "{guid}"' in (ROOT / "fmu" / "build" / "gen" / "kc_variables.h").read_text()
    assert _guid(gen, copy) == guid  # the same files elsewhere: the same GUID


@pytest.mark.parametrize("name", ["state_check.c", "model.h", "solver.c", "fmi2_shim.c", "gen_vehicle_schema.py",
                                  "gen_variables.py", "variables.csv", "vehicle_schema.csv"])
def test_one_changed_byte_of_any_input_changes_the_guid(copy: dict[str, Path], name: str) -> None:
    gen = _gen_variables()
    before = _guid(gen, copy)
    path = copy["dir"] / "src" / name if (copy["dir"] / "src" / name).is_file() else copy["dir"] / name
    original = path.read_bytes()
    try:
        changed = bytearray(original)
        changed[len(changed) // 2] ^= 0x01
        path.write_bytes(bytes(changed))
        assert _guid(gen, copy) != before
        path.write_bytes(original.replace(b"\n", b"\r\n"))  # line endings alone: not another build
        assert _guid(gen, copy) == before
    finally:
        path.write_bytes(original)
    assert _guid(gen, copy) == before


def test_a_new_source_file_changes_the_guid(copy: dict[str, Path]) -> None:
    gen = _gen_variables()
    before = _guid(gen, copy)
    extra = copy["dir"] / "src" / "extra.h"
    extra.write_text("/* a new header */\n")
    try:
        assert _guid(gen, copy) != before
    finally:
        extra.unlink()


@pytest.mark.parametrize("fmu", [FMU_PATH, EMPTY_FMU], ids=["full", "empty"])
def test_the_fmu_and_its_entries_are_readable_by_every_user(fmu: Path) -> None:
    require_built(fmu, ".venv/bin/python fmu/build.py --variant all")
    assert stat.S_IMODE(fmu.stat().st_mode) == 0o644
    with zipfile.ZipFile(fmu) as zf:
        infos = zf.infolist()
    folders = {i.filename.rstrip("/") for i in infos if i.is_dir()}
    files = [i for i in infos if not i.is_dir()]
    assert files and folders >= {"binaries", "binaries/linux64", "sources", "resources", "documentation"}
    for info in infos:
        mode = info.external_attr >> 16
        assert info.create_system == 3, info.filename  # Unix: extractors apply the mode
        if info.is_dir():
            assert stat.S_ISDIR(mode) and stat.S_IMODE(mode) == 0o755, (info.filename, oct(mode))
        else:
            expected = 0o755 if info.filename.startswith("binaries/") else 0o644
            assert stat.S_ISREG(mode) and stat.S_IMODE(mode) == expected, (info.filename, oct(mode))
    for info in files:  # every folder on the way to a file has its own entry
        parts = info.filename.split("/")[:-1]
        for k in range(1, len(parts) + 1):
            assert "/".join(parts[:k]) in folders, info.filename
