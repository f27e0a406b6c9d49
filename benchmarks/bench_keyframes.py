"""Seconds to key 55 SMPL-X bones × 1,800 frames (one minute at 30 fps): bulk foreach_set vs keyframe_insert.

    blender -b --factory-startup -P benchmarks/bench_keyframes.py -- [--frames 1800] [--skip-slow]
    build/blender-venvs/bpy-5.0.1/bin/python benchmarks/bench_keyframes.py -- --frames 1800   # any bpy module

Both write the same channels (4 quaternion curves per bone + 3 pelvis location curves, 223 F-curves)
onto the add-on's SMPL-X rig. "bulk" is what Generate does (keyframe_points.add + foreach_set per
F-curve, blender/keyframes.py); "keyframe_insert" is the per-bone-per-frame way of the SMPL-X add-ons.
Prints figures; asserts nothing.
"""
import argparse
import os
import sys
import time

import bpy
import numpy as np

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
sys.path.insert(0, os.path.join(ROOT, "addon"))
sys.path.insert(0, os.path.join(os.environ.get("FT_BUILD_DIR", os.path.join(ROOT, "build")), "python"))

import freetalker as ft  # noqa: E402
import freetalker_blender  # noqa: E402
from freetalker_blender.blender import compat, keyframes, rig as rig_module  # noqa: E402
from freetalker_blender.core import keyframe_arrays, quaternions as quat  # noqa: E402

argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
p = argparse.ArgumentParser()
p.add_argument("--frames", type=int, default=1800)
p.add_argument("--skip-slow", action="store_true")
args = p.parse_args(argv)

freetalker_blender.register()
bpy.ops.wm.read_homefile(use_empty=True)
rig = rig_module.create_rig(bpy.context, with_proxy=False)
bones = list(ft.smplx_skeleton().names)
rng = np.random.default_rng(0)
rotations = quat.make_continuous(quat.normalize(rng.normal(size=(args.frames, len(bones), 4))))
locations = rng.normal(size=(args.frames, 3))
frames = keyframe_arrays.key_frames(1, args.frames)
keys = args.frames * (len(bones) * 4 + 3)

start = time.perf_counter()
channels = keyframe_arrays.pose_channels(frames, bones, rotations, "pelvis", locations)
action, slot = keyframes.write_action(rig, "bulk", channels)
compat.assign_action(rig, action, slot)
bulk = time.perf_counter() - start
assert all(len(c.keyframe_points) == args.frames for c in compat.action_fcurves(action, slot))
print(f"bench_keyframes: {len(bones)} bones x {args.frames} frames = {keys:,} keys on {len(channels)} F-curves "
      f"(Blender {bpy.app.version_string})")
print(f"  bulk (keyframe_points.add + foreach_set): {bulk:8.3f} s")

if not args.skip_slow:
    rig.animation_data.action = bpy.data.actions.new("one by one")
    start = time.perf_counter()
    keyframes.insert_keys_one_by_one(rig, bones, frames, rotations, locations)
    slow = time.perf_counter() - start
    one_by_one = compat.current_action(rig)
    assert all(len(c.keyframe_points) == args.frames for c in compat.action_fcurves(one_by_one, compat.current_slot(rig)))
    print(f"  keyframe_insert per bone per frame:       {slow:8.3f} s   ({slow / bulk:.0f}x slower)")
