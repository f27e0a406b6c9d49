"""FK + 659-d encode throughput: the native core next to a straightforward numpy implementation of the
same steps, in one process, on the same 10,000-frame motion.

    PYTHONPATH=build/python /usr/bin/python3 benchmarks/bench_fk_encode.py [--frames 10000] [--repeats 3]

The numpy version is vectorised over frames (a Python loop over the 55 joints for FK, as a numpy user
would write it) and is checked against the native result before timing is reported.
"""
import argparse
import time

import numpy as np

import freetalker as ft
from freetalker import feature_layout as L


def quat_to_matrix(q):
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)], -1),
        np.stack([2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)], -1),
        np.stack([2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def numpy_fk(rest, parents, rotations, translation):
    mats = quat_to_matrix(rotations)
    frames = rotations.shape[0]
    world = np.empty((frames, 55, 3, 3))
    pos = np.empty((frames, 55, 3))
    for j, p in enumerate(parents):
        if p < 0:
            world[:, j] = mats[:, j]
            pos[:, j] = rest[j] + translation
        else:
            world[:, j] = world[:, p] @ mats[:, j]
            pos[:, j] = pos[:, p] + world[:, p] @ (rest[j] - rest[p])
    return pos


def yaw_matrices(angle):
    c, s = np.cos(angle), np.sin(angle)
    m = np.zeros(angle.shape + (3, 3))
    m[..., 0, 0], m[..., 0, 2], m[..., 1, 1], m[..., 2, 0], m[..., 2, 2] = c, s, 1, -s, c
    return m


def gaussian_nearest(x, sigma=20.0):
    radius = int(4 * sigma + 0.5)
    k = np.exp(-0.5 * (np.arange(-radius, radius + 1) / sigma) ** 2)
    k /= k.sum()
    padded = np.concatenate([np.repeat(x[:1], radius, 0), x, np.repeat(x[-1:], radius, 0)], 0)
    return np.stack([np.convolve(padded[:, c], k, mode="valid") for c in range(x.shape[1])], 1)


def numpy_encode(rest, parents, rotations, translation):
    P = numpy_fk(rest, parents, rotations, translation)
    P = P - np.array([P[0, 0, 0], P[..., 1].min(), P[0, 0, 2]])
    across = (P[:, 2] - P[:, 1]) + (P[:, 17] - P[:, 16])
    fwd = np.stack([across[:, 2], np.zeros(len(P)), -across[:, 0]], 1)
    fwd = gaussian_nearest(fwd / np.linalg.norm(fwd, axis=1, keepdims=True))
    heading = np.arctan2(fwd[:, 0], fwd[:, 2])
    G = P @ yaw_matrices(np.array(-heading[0])).T
    heading = heading - heading[0]
    to_heading = yaw_matrices(-heading)  # (T, 3, 3)
    T = len(P)
    out = np.zeros((T - 1, 659))
    out[:, 0] = np.remainder(heading[1:] - heading[:-1] + np.pi, 2 * np.pi) - np.pi
    v = np.einsum("tij,tj->ti", to_heading[1:], G[1:, 0] - G[:-1, 0])
    out[:, 1], out[:, 2], out[:, 3] = v[:, 0], v[:, 2], G[:-1, 0, 1]
    ground = G[:, 0] * np.array([1, 0, 1])
    ric = np.einsum("tij,tkj->tki", to_heading, G - ground[:, None])
    out[:, L.RIC:L.ROTATIONS] = ric[:-1, 1:].reshape(T - 1, -1)
    m = quat_to_matrix(rotations[:-1, 1:])
    out[:, L.ROTATIONS:L.VELOCITIES] = np.concatenate([m[..., :, 0], m[..., :, 1]], -1).reshape(T - 1, -1)
    vel = np.einsum("tij,tkj->tki", to_heading[:-1], G[1:] - G[:-1])
    out[:, L.VELOCITIES:L.CONTACTS] = vel.reshape(T - 1, -1)
    feet = G[:, [7, 10, 8, 11]]
    out[:, L.CONTACTS:] = (np.sum((feet[1:] - feet[:-1]) ** 2, -1) < 0.002)
    return P, out


def best(repeats, fn):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=10000)
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()

    rng = np.random.default_rng(42)
    skel = ft.smplx_skeleton()
    rest, parents = np.asarray(skel.rest), list(skel.parents)
    rotations = ft.quat_from_axis_angle(rng.normal(scale=0.3, size=(args.frames, 55, 3)))
    translation = np.stack([0.01 * np.arange(args.frames), np.full(args.frames, 0.3), np.zeros(args.frames)], 1)
    clip = ft.MotionClip(rotations, translation, 20.0)

    native_feats, _ = ft.encode(clip)
    _, numpy_feats = numpy_encode(rest, parents, rotations, translation)
    err = np.abs(native_feats - numpy_feats).max()
    assert err < 1e-6, f"numpy and native encodings disagree by {err}"

    t_native_fk = best(args.repeats, lambda: ft.fk(clip))
    t_numpy_fk = best(args.repeats, lambda: numpy_fk(rest, parents, rotations, translation))
    t_native_enc = best(args.repeats, lambda: ft.encode(clip))
    t_numpy_enc = best(args.repeats, lambda: numpy_encode(rest, parents, rotations, translation))
    n = args.frames
    print(f"{n} frames, best of {args.repeats}; numpy and native agree to {err:.1e}")
    print(f"{'step':<22}{'native ms':>11}{'numpy ms':>11}{'native/numpy speed':>20}")
    print(f"{'FK':<22}{t_native_fk * 1e3:>11.1f}{t_numpy_fk * 1e3:>11.1f}{t_numpy_fk / t_native_fk:>19.2f}x")
    print(f"{'FK + encode 659':<22}{t_native_enc * 1e3:>11.1f}{t_numpy_enc * 1e3:>11.1f}{t_numpy_enc / t_native_enc:>19.2f}x")
    print(f"native FK + encode: {n / t_native_enc:,.0f} frames/s; numpy: {n / t_numpy_enc:,.0f} frames/s")


if __name__ == "__main__":
    main()
