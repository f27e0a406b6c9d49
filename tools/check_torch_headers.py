"""Compile every translation unit that includes torch against another libtorch's headers (syntax and
types only: nothing is linked or run), e.g. the PyTorch that a GPU machine ships, to find API breaks
before a build there (issue 20, "the GPU path").

    pip download --no-deps torch==2.11.0 -d /tmp/wheel && unzip -q /tmp/wheel/torch-*.whl 'torch/include/*' -d /tmp/t
    /usr/bin/python3 tools/check_torch_headers.py /tmp/t/torch/include [--build build] [--jobs 2]

It reads BUILD/compile_commands.json (the CMake build made by ./setup.sh), swaps Debian's torch include
folders for the given ones and runs each command with -fsyntax-only. Prints one line per file and a
summary; exits 1 when any file fails, with the compiler's first errors.
"""
import argparse
import concurrent.futures
import json
import os
import shlex
import subprocess
import sys

DEBIAN_TORCH_API = "/usr/include/torch/csrc/api/include"

p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
p.add_argument("include", help="the other libtorch's include folder (torch/include in a PyTorch wheel)")
p.add_argument("--build", default="build", help="CMake build folder with compile_commands.json")
p.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
p.add_argument("--only", nargs="*", default=[], help="check only files whose path contains one of these")
args = p.parse_args()

include = os.path.abspath(args.include)
if not os.path.isdir(os.path.join(include, "ATen")):
    sys.exit(f"{include}: no libtorch headers here (expected ATen/ and torch/csrc/api/include/)")
commands_file = os.path.join(args.build, "compile_commands.json")
if not os.path.isfile(commands_file):
    sys.exit(f"{commands_file}: not found (run ./setup.sh, or give --build)")

swap = f"-isystem {include} -isystem {include}/torch/csrc/api/include"
units = []
for entry in json.load(open(commands_file)):
    if DEBIAN_TORCH_API not in entry["command"]:
        continue
    if args.only and not any(part in entry["file"] for part in args.only):
        continue
    words = shlex.split(entry["command"].replace(f"-isystem {DEBIAN_TORCH_API}", swap))
    at = words.index("-o")
    del words[at:at + 2]
    units.append((entry["directory"], entry["file"], [w for w in words if w != "-O3"] + ["-fsyntax-only"]))
if not units:
    sys.exit(f"{commands_file}: no translation unit includes Debian's torch ({DEBIAN_TORCH_API})")


def check(unit):
    directory, source, words = unit
    done = subprocess.run(words, cwd=directory, capture_output=True, text=True)
    return source, done.returncode, done.stderr


failed = 0
with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
    for source, code, errors in pool.map(check, units):
        print(("OK   " if code == 0 else "FAIL ") + os.path.relpath(source), flush=True)
        if code != 0:
            failed += 1
            print("\n".join([line for line in errors.splitlines() if "error" in line][:5]))
print(f"{len(units) - failed} of {len(units)} translation units compile against {include}")
sys.exit(1 if failed else 0)
