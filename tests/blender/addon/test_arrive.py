"""Walk to a mark (issue 19 §4) in the add-on: a segment's mark — an object in the scene or a typed
point — brings the rig's pelvis over it by the segment's end (within 0.2 m), facing the object's front
when asked, on the SMPL-X rig and on a retargeted character; headless timelines carry their marks and
their keys."""
import json
import math

import bpy
import numpy as np

from conftest import add_segment
from freetalker_blender.blender import cli, generate, native, props
from test_retarget import MIXAMO, mixamo_character

TOLERANCE_M = 0.2
WALK = dict(steps=10, method="ddim", threads=1)  # the shipped model: it walks (the tiny random one jumps metres a frame)


def walk_to(scene, mark=None, face=False, x=0.0, ahead=2.0):
    item = add_segment(scene, 1, 121, text="a person walks forward", gamma=2.5)  # 5 s at 24 fps
    item.use_arrive, item.arrive_target, item.use_arrive_facing = True, mark, face
    item.arrive_x, item.arrive_z = x, ahead
    return item


def empty_at(x, y, turn=0.0):
    obj = bpy.data.objects.new("Mark", None)
    bpy.context.scene.collection.objects.link(obj)
    obj.location, obj.rotation_euler = (x, y, 0.0), (0.0, 0.0, turn)
    return obj


def bone_ground(scene, rig, bone, frame):
    scene.frame_set(frame)
    return np.array(tuple(rig.matrix_world @ rig.pose.bones[bone].head))[:2]


def facing(scene, rig, frame):
    """The way the SMPL-X rig's hips face at `frame`, as an angle about +Z from −Y (Blender's front)."""
    scene.frame_set(frame)
    left = rig.matrix_world @ rig.pose.bones["left_hip"].head - rig.matrix_world @ rig.pose.bones["right_hip"].head
    front = np.cross(np.array(tuple(left)), [0.0, 0.0, 1.0])
    return math.degrees(math.atan2(front[0], -front[1]))


def test_the_rig_walks_to_a_mark_object_and_faces_its_front(fresh_scene):
    bpy.ops.freetalker.add_rig()
    rig = fresh_scene.freetalker.target
    mark = empty_at(1.0, -2.5, turn=math.pi / 2)  # −Y turned +90° about Z: its front is +X
    walk_to(fresh_scene, mark, face=True)
    generate.generate_now(fresh_scene, **WALK)
    reached = bone_ground(fresh_scene, rig, "pelvis", 120)
    print(f"pelvis at {reached}, mark at (1.0, -2.5); facing {facing(fresh_scene, rig, 120):.1f}°")
    assert np.linalg.norm(reached - [1.0, -2.5]) < TOLERANCE_M
    assert abs(facing(fresh_scene, rig, 120) - 90.0) < 20.0  # front −Y → +X is a +90° turn about Z
    assert np.linalg.norm(bone_ground(fresh_scene, rig, "pelvis", 1)) < 0.1  # it started where the rig stands


def test_a_typed_mark_is_measured_from_where_the_segment_starts(fresh_scene):
    bpy.ops.freetalker.add_rig()
    rig = fresh_scene.freetalker.target
    walk_to(fresh_scene, x=0.5, ahead=2.0)  # 0.5 m to its left (+X), 2 m ahead (−Y in Blender)
    generate.generate_now(fresh_scene, **WALK)
    moved = bone_ground(fresh_scene, rig, "pelvis", 120) - bone_ground(fresh_scene, rig, "pelvis", 1)
    assert np.linalg.norm(moved - [0.5, -2.0]) < TOLERANCE_M, moved


def test_a_retargeted_character_walks_to_the_mark_too(fresh_scene):
    rig = mixamo_character(fresh_scene)  # 1.1× SMPL-X, under the FBX importer's rotation and 0.01 scale
    fresh_scene.freetalker.target = rig
    walk_to(fresh_scene, empty_at(-1.0, -2.0))
    generate.generate_now(fresh_scene, **WALK)
    reached = bone_ground(fresh_scene, rig, f"mixamorig:{MIXAMO['pelvis']}", 120)
    print(f"hips at {reached}, mark at (-1.0, -2.0)")
    assert np.linalg.norm(reached - [-1.0, -2.0]) < TOLERANCE_M


def test_headless_timelines_keep_their_marks(fresh_scene):
    marks = [{"arrive": [1.0, 2.0], "arrive_in": "segment"},
             {"arrive": [0.0, 4.0], "arrive_in": "talk", "arrive_facing": 90.0}]
    fresh_scene.freetalker.pose_keys.add().frame = 5  # a kept pose of the .blend's own talk: replaced
    loaded = native.load().load_timeline({"fps": 24, "segments": [
        {"start": 0, "end": 4, "text": "walks forward", **marks[0]}, {"start": 4, "end": 8, "text": "turns", **marks[1]}],
        "keys": [{"time": 2.0, "rotations": {"right_elbow": [0.8823, 0.0, -0.4706, 0.0]}, "ease": 0.75}]})
    cli.load_segments(fresh_scene, loaded)
    (key,) = fresh_scene.freetalker.pose_keys  # the timeline's keys, in scene frames
    assert key.frame == fresh_scene.frame_start + 48 and json.loads(key.data)["ease"] == 0.75
    assert "right_elbow" in json.loads(key.data)["rotations"]
    got = [s.arrive for s in props.core_segments(fresh_scene.freetalker)]
    assert got[0] == marks[0] and got[1]["arrive"] == marks[1]["arrive"] and got[1]["arrive_in"] == "talk"
    assert abs(got[1]["arrive_facing"] - 90.0) < 1e-4  # through a float property
