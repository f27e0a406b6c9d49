"""The SMPL-X rig: an armature with the SMPL-X joints under a `root` bone, plus a proxy body skinned to it.

Rest pose = the project's skeleton (ft.smplx_skeleton(), Y up, metres) converted to Blender's Z up
by core.axes. Bone heads sit exactly on the joints; tails point at a child joint (core.bone_map) and
only decide how bones look: the pose maths reads each bone's rest orientation (core.rig_pose).
"""
from __future__ import annotations

import bpy
import numpy as np

from ..core import axes, bone_map, proxy_body
from . import native

ROOT_TAIL = (0.0, 0.0, 0.1)
MIN_BONE_LENGTH = 0.015  # metres; Blender deletes zero-length bones


def skeleton_layout(ft):
    """names, parents, rest heads (J, 3, Blender axes) and tails of the bundled SMPL-X skeleton."""
    skeleton = ft.smplx_skeleton()
    names = list(skeleton.names)
    parents = [int(p) for p in skeleton.parents]
    heads = axes.vectors_to_blender(np.asarray(skeleton.rest))
    children = {i: [] for i in range(len(names))}
    for j, p in enumerate(parents):
        if p >= 0:
            children[p].append(j)
    tails = np.empty_like(heads)
    for j, name in enumerate(names):
        kids = [names[k] for k in children[j]]
        target = bone_map.tail_child(name, kids)
        if target is not None:
            tail = heads[names.index(target)]
        elif name == "head":
            tail = heads[j] + np.array([0.0, 0.0, 0.2])
        else:  # a leaf continues its parent's direction, a bit shorter
            p = parents[j]
            direction = heads[j] - heads[p] if p >= 0 else np.array([0.0, 0.0, 1.0])
            length = np.linalg.norm(direction)
            tail = heads[j] + direction / max(length, 1e-9) * max(0.5 * length, MIN_BONE_LENGTH)
        if np.linalg.norm(tail - heads[j]) < MIN_BONE_LENGTH:
            tail = heads[j] + np.array([0.0, 0.0, MIN_BONE_LENGTH])
        tails[j] = tail
    return names, parents, heads, tails


def create_rig(context, with_proxy: bool = True, name: str = bone_map.RIG_OBJECT_NAME):
    """Adds the rig (and its proxy body) to the active collection; returns the armature object."""
    ft = native.load()
    names, parents, heads, tails = skeleton_layout(ft)
    armature = bpy.data.armatures.new(name)
    rig = bpy.data.objects.new(name, armature)
    context.collection.objects.link(rig)
    rig.location = context.scene.cursor.location  # where Blender puts new objects; the maths is in armature space
    rig["smplx_gender"] = "neutral"  # the SMPL-X add-ons' object property
    rig.show_in_front = True

    previous_active = context.view_layer.objects.active
    previous_mode = context.object.mode if context.object else "OBJECT"
    if previous_mode != "OBJECT":
        bpy.ops.object.mode_set(mode="OBJECT")
    context.view_layer.objects.active = rig
    bpy.ops.object.mode_set(mode="EDIT")
    try:
        root = armature.edit_bones.new(bone_map.ROOT_BONE)
        root.head, root.tail = (0.0, 0.0, 0.0), ROOT_TAIL
        edit = []
        for j, bone_name in enumerate(names):
            bone = armature.edit_bones.new(bone_name)
            bone.head, bone.tail, bone.roll = tuple(heads[j]), tuple(tails[j]), 0.0
            bone.parent = root if parents[j] < 0 else edit[parents[j]]
            bone.use_connect = False
            edit.append(bone)
        root.use_deform = False
    finally:
        bpy.ops.object.mode_set(mode="OBJECT")
    for pose_bone in rig.pose.bones:
        pose_bone.rotation_mode = "QUATERNION"
    if with_proxy:
        add_proxy_body(context, rig, names, heads, tails)
    context.view_layer.objects.active = rig
    rig.select_set(True)
    if previous_active is not None and previous_active is not rig:
        previous_active.select_set(False)
    return rig


def add_proxy_body(context, rig, names, heads, tails):
    verts, faces, vertex_bone = proxy_body.build(names, heads, tails)
    mesh = bpy.data.meshes.new(bone_map.PROXY_OBJECT_NAME)
    mesh.from_pydata([tuple(v) for v in verts], [], faces)
    mesh.update()
    body = bpy.data.objects.new(bone_map.PROXY_OBJECT_NAME, mesh)
    context.collection.objects.link(body)
    body.parent = rig
    groups = {}
    for index, bone in enumerate(vertex_bone):
        groups.setdefault(bone, []).append(index)
    for bone, indices in groups.items():
        body.vertex_groups.new(name=bone).add(indices, 1.0, "REPLACE")
    modifier = body.modifiers.new("Armature", "ARMATURE")
    modifier.object = rig
    body.hide_select = True  # clicking the figure should select the rig, not the proxy
    return body


def find_rig(scene, joint_names):
    """The scene's target rig: the settings' target, else the active object, else the only SMPL-X armature."""
    settings = scene.freetalker
    if settings.target is not None and settings.target.name in scene.objects:
        return settings.target
    candidates = [o for o in scene.objects if o.type == "ARMATURE"
                  and bone_map.is_smplx_rig(joint_names, [b.name for b in o.data.bones])]
    active = bpy.context.view_layer.objects.active if bpy.context.view_layer else None
    if active in candidates:
        return active
    return candidates[0] if candidates else None


def bone_rest_quaternions(rig, bones):
    """(J, 4) armature-space rest orientations of `bones` (identity where the rig has no such bone)."""
    out = np.tile([1.0, 0.0, 0.0, 0.0], (len(bones), 1))
    for j, name in enumerate(bones):
        if name is not None:
            out[j] = tuple(rig.data.bones[name].matrix_local.to_quaternion())
    return out


def rig_scale(rig, mapping, skeleton_rest_blender) -> float:
    """Rig units per metre, from the rest distance pelvis → neck compared with the skeleton's (1 for our rig)."""
    names = [b for b in mapping]
    try:
        pelvis, neck = names[0], names[12]  # SMPL-X joints 0 and 12
    except IndexError:
        return 1.0
    if pelvis is None or neck is None:
        return 1.0
    rig_length = (rig.data.bones[neck].head_local - rig.data.bones[pelvis].head_local).length
    skeleton_length = float(np.linalg.norm(skeleton_rest_blender[12] - skeleton_rest_blender[0]))
    return rig_length / skeleton_length if rig_length > 1e-9 and skeleton_length > 1e-9 else 1.0
