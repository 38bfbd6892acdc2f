#!/usr/bin/env bash
# Idempotent set-up of a kcrig machine (developer or CI):
#   1. Debian packages gcc, make, cmake (and python3-venv if venv is unusable), MinGW-w64 (the FMU's
#      win64 binary), wine64 (its tests), LibreOffice Calc and poppler-utils (rendering written
#      workbooks), only when missing;
#   2. the virtual environment .venv (python3 -m venv) with `pip install -e '.[test]'`, redone only
#      when pyproject.toml changed;
#   3. the FMUs: fmu/build.py --variant all (which rebuilds only what changed).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"

missing=()
for tool in gcc make cmake; do
    command -v "$tool" >/dev/null 2>&1 || missing+=("$tool")
done
if ! python3 -c 'import ensurepip, venv' >/dev/null 2>&1; then
    missing+=(python3-venv)
fi
command -v x86_64-w64-mingw32-gcc >/dev/null 2>&1 || missing+=(gcc-mingw-w64-x86-64)
[ -x /usr/lib/wine/wine64 ] || command -v wine64 >/dev/null 2>&1 || missing+=(wine64)
# LibreOffice (headless) renders written workbooks in the tests and docs; pdftoppm turns its PDF into PNG.
command -v soffice >/dev/null 2>&1 || missing+=(libreoffice-calc-nogui)
command -v pdftoppm >/dev/null 2>&1 || missing+=(poppler-utils)
if [ "${#missing[@]}" -gt 0 ]; then
    SUDO=""
    if [ "$(id -u)" -ne 0 ]; then
        SUDO="sudo"
    fi
    echo "bootstrap: installing Debian packages: ${missing[*]}"
    $SUDO apt-get update
    $SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends "${missing[@]}"
fi

if [ ! -x .venv/bin/python ]; then
    echo "bootstrap: creating .venv"
    python3 -m venv .venv
fi

stamp=".venv/.kcrig-install.sha256"
want="$(sha256sum pyproject.toml | cut -d' ' -f1)"
if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want" ] || ! .venv/bin/python -c 'import kcengine, fmpy, pytest' \
        >/dev/null 2>&1 || [ ! -x .venv/bin/ruff ]; then
    echo "bootstrap: pip install -e '.[test]'"
    .venv/bin/python -m pip install --disable-pip-version-check -q -e '.[test]'
    echo "$want" > "$stamp"
fi

.venv/bin/python fmu/build.py --variant all
.venv/bin/python tools/build_native.py
