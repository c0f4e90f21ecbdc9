#!/usr/bin/env python3
"""Largest per-frame joint turn of every clip in motionmill archives (README "Constraints in numbers").

For each clip: the angle between consecutive frames' local rotations per joint, the largest
over the joints, then its 99th and 99.9th percentiles and maximum over the frames. A second
archive (e.g. the same job without contacts) adds the per-joint p99 of both, for the joints
where either exceeds --joint-threshold degrees.

Usage: bench/e2e/joint_turns.py ARCHIVE.h5 [BASELINE.h5] [--joint-threshold DEG]
Needs numpy and h5py (Debian: python3-numpy python3-h5py).
"""
import argparse

import h5py
import numpy as np


def turns(quats):
    """[F, J, 4] unit quaternions -> [F - 1, J] angles in degrees between consecutive frames."""
    q = np.asarray(quats, dtype=np.float64)
    dot = np.abs(np.sum(q[1:] * q[:-1], axis=-1)).clip(0.0, 1.0)
    return np.degrees(2.0 * np.arccos(dot))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("archive")
    parser.add_argument("baseline", nargs="?")
    parser.add_argument("--joint-threshold", type=float, default=10.0)
    args = parser.parse_args()
    with h5py.File(args.archive, "r") as a:
        base = h5py.File(args.baseline, "r") if args.baseline else None
        for name, clip in a["clips"].items():
            t = turns(clip["local_rotations"])
            if t.size == 0:
                continue
            worst = t.max(axis=1)
            print(f"{name}: p99 {np.percentile(worst, 99):.2f} deg, p99.9 {np.percentile(worst, 99.9):.2f}, "
                  f"max {worst.max():.2f} (frame {int(worst.argmax()) + 1})")
            if base is not None and name in base["clips"]:
                tb = turns(base["clips"][name]["local_rotations"])
                for j in range(t.shape[1]):
                    pa, pb = np.percentile(t[:, j], 99), np.percentile(tb[:, j], 99)
                    if max(pa, pb) > args.joint_threshold:
                        print(f"  joint {j}: p99 {pa:.1f} deg, baseline {pb:.1f}")
        if base is not None:
            base.close()


if __name__ == "__main__":
    main()
