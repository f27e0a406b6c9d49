#!/usr/bin/env bash
# Regenerates the typed stubs python/freetalker/_native.pyi and _engine.pyi from the built modules with
# pybind11-stubgen (a developer tool, installed from PyPI into build/stubgen-venv on first use). Run it
# after changing a binding; tests/python/test_stubs.py fails while a stub and its module disagree.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR=${FT_BUILD_DIR:-build}
VENV=$BUILD_DIR/stubgen-venv
if [[ ! -x $VENV/bin/pybind11-stubgen ]]; then
  /usr/bin/python3 -m venv --system-site-packages "$VENV"   # numpy from Debian, as the module uses
  "$VENV/bin/pip" install -q pybind11-stubgen
fi
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
for module in _native _engine; do
  PYTHONPATH=$BUILD_DIR/python "$VENV/bin/pybind11-stubgen" "freetalker.$module" -o "$OUT" --numpy-array-use-type-var \
    --ignore-all-errors >/dev/null
  if [[ -d $OUT/freetalker/$module ]]; then
    # A module with submodules comes out as a package; fold each submodule in as a namespace class so
    # the stub stays one file beside the extension module.
    /usr/bin/python3 - "$OUT/freetalker/$module" "python/freetalker/$module.pyi" <<'PY'
import pathlib, re, sys
pkg, out = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
text = (pkg / "__init__.pyi").read_text()
for sub in sorted(pkg.glob("*.pyi")):
    if sub.name == "__init__.pyi":
        continue
    body = [l for l in sub.read_text().splitlines() if not l.startswith(("from __future__", "import "))]
    block = f"class {sub.stem}:\n" + "\n".join("    " + l if l.strip() else "" for l in body) + "\n"
    text = text.replace(f"from . import {sub.stem}\n", "")
    text = text.rstrip("\n") + "\n" + block
out.write_text(text)
PY
  else
    cp "$OUT/freetalker/$module.pyi" "python/freetalker/$module.pyi"
  fi
  echo "make_stubs: python/freetalker/$module.pyi"
done
