"""The layout rules of docs/ARCHITECTURE.md, checked on the tree: stage folders mirrored across the
public headers, the sources and the native tests; torch only behind the engine boundary; every header
implemented by the source of its name; one binding file per bound header."""
import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
INCLUDE = ROOT / "native" / "include" / "freetalker"
SRC = ROOT / "native" / "src"
TESTS = ROOT / "tests" / "native"


def cmake_list(name):
    text = (ROOT / "CMakeLists.txt").read_text()
    return re.search(rf"set\({name} ([^)]*)\)", text).group(1).split()


CORE, TORCH = cmake_list("FT_CORE_STAGES"), cmake_list("FT_TORCH_STAGES")
STAGES = CORE + TORCH
INCLUDE_RE = re.compile(r'^\s*#include\s+[<"]([^>"]+)[>"]', re.M)
# Headers with no out-of-line definitions, and headers whose other half is a second source file.
HEADER_ONLY = {"base/error.h", "base/types.h", "base/constants.h", "timeline/generated_motion.h",
               "timeline/segment_label.h"}


def includes(path):
    return INCLUDE_RE.findall(path.read_text(encoding="utf-8"))


def test_every_folder_is_a_stage_and_sources_mirror_headers():
    for root in (INCLUDE, SRC, TESTS):
        folders = {p.name for p in root.iterdir() if p.is_dir()}
        assert folders <= set(STAGES), f"{root}: folders outside the stages {STAGES}: {folders - set(STAGES)}"
    assert not list(INCLUDE.glob("*.h")), "public headers belong in a stage folder"
    assert not list(SRC.glob("*.cc")), "sources belong in a stage folder"
    assert {p.name for p in SRC.iterdir() if p.is_dir()} == {p.name for p in INCLUDE.iterdir() if p.is_dir()}


@pytest.mark.parametrize("stage", CORE)
def test_core_stages_never_reach_torch_or_the_engine(stage):
    for path in sorted((INCLUDE / stage).glob("*.h")) + sorted((SRC / stage).glob("*")):
        for inc in includes(path):
            assert not inc.startswith(("torch/", "ATen/", "c10/")), f"{path.relative_to(ROOT)} includes {inc}"
            assert not inc.startswith(tuple(f"freetalker/{t}/" for t in TORCH)), \
                f"{path.relative_to(ROOT)} (core stage {stage}) includes the engine header {inc}"


def test_every_header_is_implemented_by_the_source_of_its_name():
    missing = []
    for header in sorted(INCLUDE.glob("*/*.h")):
        rel = header.relative_to(INCLUDE).as_posix()
        if rel in HEADER_ONLY:
            continue
        source = SRC / header.parent.name / (header.stem + ".cc")
        if not source.exists():
            missing.append(rel)
    assert not missing, f"headers without src/<stage>/<name>.cc (or list them as header-only): {missing}"


def test_each_source_includes_its_own_header_first():
    for source in sorted(SRC.glob("*/*.cc")):
        header = INCLUDE / source.parent.name / (source.stem + ".h")
        if header.exists():
            first = includes(source)[0]
            assert first == f"freetalker/{source.parent.name}/{source.stem}.h", \
                f"{source.relative_to(ROOT)} should include its own header first, not {first}"


def test_each_binding_file_binds_the_header_of_its_name():
    for binding in sorted((ROOT / "python").glob("*bindings/bind_*.cc")):
        name = binding.stem[len("bind_"):]
        headers = list(INCLUDE.glob(f"*/{name}.h"))
        assert headers, f"{binding.relative_to(ROOT)} has no public header {name}.h"
        stage = headers[0].parent.name
        assert f"freetalker/{stage}/{name}.h" in includes(binding), f"{binding.name} does not include its header"
