"""A simple proxy body: one closed spindle per bone, rigidly skinned to it, so renders show a figure.

It is not the SMPL-X mesh (that is licensed and never shipped); it only makes motion readable in the
viewport and in previews. Pure geometry: vertices, faces and the bone each vertex follows.
"""
from __future__ import annotations

import numpy as np

SIDES = 8
# (fraction along the bone, fraction of the radius): rounded ends so neighbouring parts overlap softly.
PROFILE = ((0.0, 0.55), (0.18, 1.0), (0.82, 1.0), (1.0, 0.55))

RADII = (  # metres, by bone-name substring, first match wins
    ("thumb", 0.010), ("index", 0.008), ("middle", 0.008), ("ring", 0.008), ("pinky", 0.007),
    ("eye", 0.012), ("jaw", 0.035), ("head", 0.085), ("neck", 0.05), ("collar", 0.05),
    ("shoulder", 0.045), ("elbow", 0.037), ("wrist", 0.03), ("pelvis", 0.12), ("spine", 0.12),
    ("hip", 0.075), ("knee", 0.052), ("ankle", 0.038), ("foot", 0.03),
)


def bone_radius(name: str) -> float:
    for key, radius in RADII:
        if key in name:
            return radius
    return 0.03


def _perpendicular_basis(direction):
    helper = np.array([0.0, 0.0, 1.0]) if abs(direction[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    u = np.cross(direction, helper)
    u /= np.linalg.norm(u)
    return u, np.cross(direction, u)


def spindle(head, tail, radius):
    """Vertices and faces (local indices) of one closed spindle from head to tail."""
    head, tail = np.asarray(head, float), np.asarray(tail, float)
    axis = tail - head
    length = np.linalg.norm(axis)
    direction = axis / length if length > 1e-9 else np.array([0.0, 0.0, 1.0])
    u, v = _perpendicular_basis(direction)
    angles = np.linspace(0.0, 2.0 * np.pi, SIDES, endpoint=False)
    ring = np.cos(angles)[:, None] * u + np.sin(angles)[:, None] * v
    verts = [head + direction * length * t + ring * radius * r for t, r in PROFILE]
    verts = np.concatenate(verts + [head[None], tail[None]])
    faces = []
    for k in range(len(PROFILE) - 1):
        for s in range(SIDES):
            a, b = k * SIDES + s, k * SIDES + (s + 1) % SIDES
            faces.append((a, b, b + SIDES, a + SIDES))
    cap_head, cap_tail = len(verts) - 2, len(verts) - 1
    last = (len(PROFILE) - 1) * SIDES
    for s in range(SIDES):
        faces.append((cap_head, (s + 1) % SIDES, s))
        faces.append((cap_tail, last + s, last + (s + 1) % SIDES))
    return verts, faces


def build(names, heads, tails, skip=("root",)):
    """(vertices (V, 3), faces [tuples], vertex_bone [V] names) for bones `names` with head/tail positions."""
    all_verts, all_faces, vertex_bone = [], [], []
    offset = 0
    for name, head, tail in zip(names, heads, tails):
        if name in skip:
            continue
        verts, faces = spindle(head, tail, bone_radius(name))
        all_verts.append(verts)
        all_faces.extend(tuple(i + offset for i in f) for f in faces)
        vertex_bone.extend([name] * len(verts))
        offset += len(verts)
    return np.concatenate(all_verts), all_faces, vertex_bone
