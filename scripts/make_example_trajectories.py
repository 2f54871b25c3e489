#!/usr/bin/python3
"""Writes the bundled example trajectories in examples/data/ (TUM format).

A greenhouse-sprayer-like drive at 10 Hz: 3.05 m straight down an aisle at 0.11 m/s with a
slight steering wander, a 90 deg turn on the spot at 3 deg/s, then 1.52 m straight.
`aisle_gt.tum` is the ground truth; `aisle_est.tum` is what a visual odometer with a 0.8 %
scale error, a small heading bias while turning and random-walk noise would report. Both start
at the identity (the vehicle frame at the first image), as agrivo's estimates do.

Deterministic: rerunning it rewrites the same files.
"""
import math
import os
import random

RATE_HZ = 10.0
DT_NS = int(1e9 / RATE_HZ)
T0_NS = 1_700_000_000_000_000_000


def segments():
    # (forward speed m/s, yaw rate rad/s, duration s)
    yield 0.11, 0.0, 3.05 / 0.11
    yield 0.0, math.radians(3.0), 30.0
    yield 0.11, 0.0, 1.52 / 0.11


def quat_from_yaw(yaw):
    return 0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)


def main():
    rng = random.Random(20261212)
    out_dir = os.path.join(os.path.dirname(__file__), "..", "examples", "data")
    os.makedirs(out_dir, exist_ok=True)
    gt = [0.0, 0.0, 0.0]
    est = [0.0, 0.0, 0.0]
    rows_gt, rows_est = [], []
    t_ns = T0_NS
    k = 0
    dt = DT_NS * 1e-9

    def emit():
        for rows, (x, y, th) in ((rows_gt, gt), (rows_est, est)):
            qx, qy, qz, qw = quat_from_yaw(th)
            rows.append(f"{t_ns // 10**9}.{t_ns % 10**9:09d} {x:.6f} {y:.6f} 0.000000 "
                        f"{qx:.9f} {qy:.9f} {qz:.9f} {qw:.9f}")

    emit()
    for v, w, duration in segments():
        n = int(round(duration / dt))
        for _ in range(n):
            wander = 0.01 * math.sin(0.7 * k * dt) if v > 0 else 0.0
            d_s, d_th = v * dt, (w + wander) * dt
            # ground truth step (midpoint heading)
            gt[0] += d_s * math.cos(gt[2] + d_th / 2)
            gt[1] += d_s * math.sin(gt[2] + d_th / 2)
            gt[2] += d_th
            # odometer step: scale error, turn bias, noise
            e_s = d_s * 1.008 + rng.gauss(0.0, 0.0002)
            e_th = d_th * (1.0 + 0.01 * (w != 0)) + rng.gauss(0.0, 0.0003)
            est[0] += e_s * math.cos(est[2] + e_th / 2)
            est[1] += e_s * math.sin(est[2] + e_th / 2)
            est[2] += e_th
            t_ns += DT_NS
            k += 1
            emit()
    header = "# t[s] x[m] y[m] z[m] qx qy qz qw  (TUM; world = vehicle frame at the first image)\n"
    for name, rows in (("aisle_gt.tum", rows_gt), ("aisle_est.tum", rows_est)):
        with open(os.path.join(out_dir, name), "w") as f:
            f.write(header)
            f.write("\n".join(rows) + "\n")
    print(f"wrote {len(rows_gt)} poses to {out_dir}")


if __name__ == "__main__":
    main()
