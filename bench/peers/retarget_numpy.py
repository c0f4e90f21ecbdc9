#!/usr/bin/python3
"""Peer baseline for the end-to-end bench (bench/e2e/run_e2e.sh): motionmill's job written
the way a competent numpy/scipy user would write it, for timing only.

Per BVH file: parse the HIERARCHY (lines), the MOTION block with np.fromstring; Euler ->
rotations with scipy.spatial.transform.Rotation, vectorised over frames (one call per
joint); FK vectorised over frames (one einsum per joint); target = the same skeleton with
scaled bones (--scale GROUP=F, groups arms/legs by CMU or meta27 names); rotations copied
onto it (the seed's transfer: both rest poses are the same shape); root translation scaled
by the leg ratio about the world origin (motionmill's leg_ratio); positions and local quaternions
written with np.save (float32).
Constraints (--contacts feet|touch): per constrained frame, scipy.optimize.least_squares
(numeric Jacobian with the block-diagonal sparsity, --batch frames per call) over rotation-vector updates of the
joints above the constrained effectors, prior ||delta||^2 + lambda ||x - target||^2:
  feet:  foot and toe joints planted at the span's mean position (height + speed thresholds
         on the transferred motion, min 3 frames);
  touch: two hands meet around their midpoint keeping the reference distance, on the
         frames given by --touch-frames A:B.
--solve-limit N stops solving after N frames (the rest are counted and the solve rate is
extrapolated; the printed figures say so).

Prints one line: files= frames= seconds= frames_per_second= solved_frames= solved_seconds=
solved_per_second= constrained_frames= extrapolated_seconds= extrapolated_frames_per_second=
"""
import argparse
import os
import sys
import time

import numpy as np

try:
    from scipy.optimize import least_squares
    from scipy.spatial.transform import Rotation
except ImportError:  # scipy is needed for the solve; Euler has a numpy fallback below
    Rotation = None
    least_squares = None

GROUPS = {
    "arms": ["LeftArm", "LeftForeArm", "RightArm", "RightForeArm"],
    "legs": ["LeftUpLeg", "LeftLeg", "RightUpLeg", "RightLeg"],
}
FEET = ["LeftFoot", "LeftToeBase", "RightFoot", "RightToeBase", "LeftToe", "RightToe"]
HANDS = ["LeftHand", "RightHand"]


def parse_bvh(path):
    with open(path, "r") as f:
        text = f.read()
    head, _, motion = text.partition("MOTION")
    names, parents, offsets, channels = [], [], [], []
    stack, pending, in_end = [], None, False
    for line in head.splitlines():
        tok = line.split()
        if not tok:
            continue
        key = tok[0]
        if key in ("ROOT", "JOINT"):
            names.append(tok[1])
            parents.append(stack[-1] if stack else -1)
            pending = len(names) - 1
            channels.append([])
        elif key == "End":
            in_end = True
        elif key == "{":
            stack.append(pending if not in_end else -2)
        elif key == "}":
            top = stack.pop()
            if top == -2:
                in_end = False
        elif key == "OFFSET" and not in_end:
            offsets.append([float(v) for v in tok[1:4]])
        elif key == "CHANNELS":
            channels[-1] = tok[2:2 + int(tok[1])]
    lines = motion.split("\n", 3)
    fps = 1.0 / float(lines[2].split(":")[1])
    data = np.fromstring(lines[3], sep=" ")
    ncols = sum(len(c) for c in channels)
    data = data.reshape(-1, ncols)
    return names, np.array(parents), np.array(offsets), channels, data, fps


def euler_matrices(order, deg):
    """order e.g. 'ZYX' (intrinsic), deg (F, 3) -> (F, 3, 3) and quats (F, 4) wxyz."""
    if Rotation is not None:
        r = Rotation.from_euler(order, deg, degrees=True)
        q = r.as_quat()  # xyzw
        return r.as_matrix(), np.concatenate([q[:, 3:], q[:, :3]], axis=1)
    rad = np.radians(deg)
    m = np.broadcast_to(np.eye(3), (deg.shape[0], 3, 3)).copy()
    for k, ax in enumerate(order):
        c, s = np.cos(rad[:, k]), np.sin(rad[:, k])
        a = np.zeros((deg.shape[0], 3, 3))
        i = "XYZ".index(ax)
        j, l = (i + 1) % 3, (i + 2) % 3
        a[:, i, i] = 1
        a[:, j, j] = c
        a[:, l, l] = c
        a[:, j, l] = -s
        a[:, l, j] = s
        m = m @ a
    w = np.sqrt(np.maximum(0, 1 + m[:, 0, 0] + m[:, 1, 1] + m[:, 2, 2])) / 2
    return m, np.stack([w, (m[:, 2, 1] - m[:, 1, 2]) / (4 * w + 1e-300), (m[:, 0, 2] - m[:, 2, 0]) / (4 * w + 1e-300),
                        (m[:, 1, 0] - m[:, 0, 1]) / (4 * w + 1e-300)], axis=1)


def local_rotations(channels, data):
    nf, nj = data.shape[0], len(channels)
    rot = np.broadcast_to(np.eye(3), (nf, nj, 3, 3)).copy()
    quat = np.zeros((nf, nj, 4))
    quat[:, :, 0] = 1
    trans = {}
    col = 0
    for j, ch in enumerate(channels):
        rcols = [col + k for k, c in enumerate(ch) if c.endswith("rotation")]
        pcols = [col + k for k, c in enumerate(ch) if c.endswith("position")]
        if len(rcols) == 3:
            order = "".join(ch[k - col][0].upper() for k in rcols)
            rot[:, j], quat[:, j] = euler_matrices(order, data[:, rcols])
        if len(pcols) == 3:
            trans[j] = data[:, pcols]
        col += len(ch)
    return rot, quat, trans


def fk(parents, offsets, rot, root):
    nf, nj = rot.shape[0], rot.shape[1]
    g = np.empty_like(rot)
    x = np.empty((nf, nj, 3))
    for j in range(nj):
        p = parents[j]
        if p < 0:
            g[:, j] = rot[:, j]
            x[:, j] = root
        else:
            g[:, j] = g[:, p] @ rot[:, j]
            x[:, j] = x[:, p] + np.einsum("fab,b->fa", g[:, p], offsets[j])
    return g, x


def scaled_offsets(names, parents, offsets, scales):
    out = offsets.copy()
    for group, factor in scales.items():
        joints = GROUPS.get(group, [group])
        for j, p in enumerate(parents):
            if p >= 0 and names[p] in joints:
                out[j] = offsets[j] * factor
    return out


def leg_length(names, offsets):
    return sum(np.linalg.norm(offsets[names.index(n)]) for n in ("LeftLeg", "LeftFoot") if n in names) or 1.0


def rotvec_matrix(v):
    """(n, 3) rotation vectors -> (n, 3, 3) (Rodrigues, vectorised)."""
    th = np.linalg.norm(v, axis=1)
    k = v / np.maximum(th, 1e-12)[:, None]
    kx = np.zeros((v.shape[0], 3, 3))
    kx[:, 0, 1], kx[:, 0, 2], kx[:, 1, 2] = -k[:, 2], k[:, 1], -k[:, 0]
    kx[:, 1, 0], kx[:, 2, 0], kx[:, 2, 1] = k[:, 2], -k[:, 1], k[:, 0]
    s, c = np.sin(th)[:, None, None], np.cos(th)[:, None, None]
    return np.eye(3) + s * kx + (1 - c) * (kx @ kx)


class BatchSolve:
    """least_squares over the joints above `effectors`, a batch of frames per call: the
    residual is vectorised over the frames and the Jacobian's block-diagonal sparsity is
    given, so the finite differences cost 3 * len(vars) evaluations per batch, not per frame."""

    def __init__(self, parents, offsets, effectors, lam=1000.0):
        self.parents, self.offsets, self.effectors, self.lam = parents, offsets, effectors, lam
        chain = set()
        for e in effectors:
            p = parents[e]
            while p > 0:  # not the root: its rotation moves everything
                chain.add(p)
                p = parents[p]
        self.vars = sorted(chain)
        needed = set(chain)
        for e in effectors:
            needed.add(e)
            p = parents[e]
            while p >= 0:
                needed.add(p)
                p = parents[p]
        self.order = sorted(needed)  # parents before children

    def positions(self, rot, root, delta):
        n = rot.shape[0]
        r = rot.copy()
        r[:, self.vars] = r[:, self.vars] @ rotvec_matrix(delta.reshape(-1, 3)).reshape(n, -1, 3, 3)
        g, x = {}, {}
        for j in self.order:
            p = self.parents[j]
            if p < 0:
                g[j], x[j] = r[:, j], root
            else:
                g[j] = g[p] @ r[:, j]
                x[j] = x[p] + np.einsum("fab,b->fa", g[p], self.offsets[j])
        return np.stack([x[e] for e in self.effectors], axis=1)  # (n, E, 3)

    def solve(self, rot, root, targets, x0):
        """rot (n, J, 3, 3), root (n, 3), targets (n, E, 3), x0 (n * 3V) -> delta, nfev."""
        from scipy.sparse import block_diag
        n, nv, ne = rot.shape[0], 3 * len(self.vars), len(self.effectors)
        sq = np.sqrt(self.lam)

        def residual(d):
            e = sq * (self.positions(rot, root, d) - targets).reshape(n, -1)
            return np.concatenate([d.reshape(n, nv), e], axis=1).ravel()

        sparsity = block_diag([np.ones((nv + 3 * ne, nv))] * n)
        res = least_squares(residual, x0, jac_sparsity=sparsity, xtol=1e-8, ftol=1e-8, tr_solver="lsmr")
        return res.x, res.nfev


def spans(mask, min_len=3):
    out, start = [], None
    for i, m in enumerate(list(mask) + [False]):
        if m and start is None:
            start = i
        elif not m and start is not None:
            if i - start >= min_len:
                out.append((start, i - 1))
            start = None
    return out


def process(path, args, out_dir, state):
    names, parents, offsets, channels, data, fps = parse_bvh(path)
    rot, quat, trans = local_rotations(channels, data)
    root = trans.get(0, np.broadcast_to(offsets[0], (data.shape[0], 3)))
    _, ref_x = fk(parents, offsets, rot, root)
    floor = np.percentile(ref_x[:, :, 1].min(axis=1), 2)
    target = scaled_offsets(names, parents, offsets, args.scale)
    ratio = leg_length(names, target) / leg_length(names, offsets)
    troot = ratio * root
    _, x = fk(parents, target, rot, troot)
    nf = data.shape[0]
    constrained = []
    if args.contacts == "feet":
        height = ref_x[:, :, 1].max() - floor
        for name in FEET:
            if name not in names:
                continue
            j = names.index(name)
            speed = np.linalg.norm(np.diff(x[:, j], axis=0, prepend=x[:1, j]), axis=1) * fps
            mask = (x[:, j, 1] - floor * ratio < 0.08 * height) & (speed < 0.6 * height)
            for a, b in spans(mask):
                anchor = x[a:b + 1, j].mean(axis=0)
                constrained += [(f, [j], anchor[None]) for f in range(a, b + 1)]
    elif args.contacts == "touch":
        lh, rh = names.index(HANDS[0]), names.index(HANDS[1])
        a, b = args.touch_frames
        for f in range(a, min(b, nf - 1) + 1):
            mid = (x[f, lh] + x[f, rh]) / 2
            half = ratio * (ref_x[f, lh] - ref_x[f, rh]) / 2
            constrained.append((f, [lh, rh], np.array([mid + half, mid - half])))
    by_frame = {}
    for f, js, tg in constrained:
        e = by_frame.setdefault(f, ([], []))
        e[0].extend(js)
        e[1].extend(tg)
    state["constrained"] += len(by_frame)
    groups = {}
    for f in sorted(by_frame):
        groups.setdefault(tuple(by_frame[f][0]), []).append(f)
    t0 = time.perf_counter()
    for key, frames in groups.items():
        s = BatchSolve(parents, target, list(key))
        for i in range(0, len(frames), args.batch):
            left = args.solve_limit - state["solved"]
            fs = np.array(frames[i:i + min(args.batch, left)])
            if len(fs) == 0:
                break
            tg = np.array([by_frame[f][1] for f in fs])
            d, nfev = s.solve(rot[fs], troot[fs], tg, np.zeros(len(fs) * 3 * len(s.vars)))
            rot[fs[:, None], np.array(s.vars)[None, :]] = (
                rot[fs][:, s.vars] @ rotvec_matrix(d.reshape(-1, 3)).reshape(len(fs), -1, 3, 3))
            state["solved"] += len(fs)
            state["nfev"] = state.get("nfev", 0) + nfev
    state["solve_seconds"] += time.perf_counter() - t0
    if by_frame and state["solved"] > 0:
        _, x = fk(parents, target, rot, troot)
        quat = Rotation.from_matrix(rot.reshape(-1, 3, 3)).as_quat().reshape(nf, -1, 4)
    stem = os.path.splitext(os.path.basename(path))[0]
    np.save(os.path.join(out_dir, stem + "_positions.npy"), x.astype(np.float32))
    np.save(os.path.join(out_dir, stem + "_rotations.npy"), quat.astype(np.float32))
    np.save(os.path.join(out_dir, stem + "_root.npy"), troot.astype(np.float32))
    return nf


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("files", nargs="+")
    ap.add_argument("--out", required=True, help="output directory for the .npy files")
    ap.add_argument("--scale", action="append", default=[], help="GROUP=F (arms, legs) or JOINT=F")
    ap.add_argument("--contacts", choices=["none", "feet", "touch"], default="none")
    ap.add_argument("--touch-frames", default="312:324")
    ap.add_argument("--solve-limit", type=int, default=2000)
    ap.add_argument("--batch", type=int, default=64, help="frames per least_squares call")
    args = ap.parse_args()
    args.scale = {k: float(v) for k, v in (s.split("=") for s in args.scale)}
    args.touch_frames = tuple(int(v) for v in args.touch_frames.split(":"))
    if args.contacts != "none" and least_squares is None:
        sys.exit("retarget_numpy.py: --contacts needs scipy (python3-scipy)")
    os.makedirs(args.out, exist_ok=True)
    state = {"constrained": 0, "solved": 0, "solve_seconds": 0.0}
    t0 = time.perf_counter()
    frames = sum(process(p, args, args.out, state) for p in sorted(args.files))
    seconds = time.perf_counter() - t0
    rate = state["solved"] / state["solve_seconds"] if state["solve_seconds"] > 0 else 0.0
    extra = (state["constrained"] - state["solved"]) / rate if rate > 0 else 0.0
    print(f"files={len(args.files)} frames={frames} seconds={seconds:.3f} frames_per_second={frames / seconds:.1f} "
          f"solved_frames={state['solved']} solved_seconds={state['solve_seconds']:.3f} solved_per_second={rate:.1f} "
          f"constrained_frames={state['constrained']} extrapolated_seconds={seconds + extra:.3f} "
          f"extrapolated_frames_per_second={frames / (seconds + extra):.1f} nfev={state.get('nfev', 0)}")


if __name__ == "__main__":
    main()
