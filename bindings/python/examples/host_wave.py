"""A host loop: the host moves its own water (here Eq. 17's wave lifted to 3D, in numpy) and
spume adds foam to it, frame by frame, through spume_sim_set_water_particles.

    python3 host_wave.py [--frames N] [--out DIR]

Writes DIR/foam_NNNN.ply (ASCII x y z kind per foam particle) and prints the foam count per
frame. Needs numpy. The wave is the one of `spume bench --host-water` (WaveTank::demo in
src/validation.rs): a 2 x 0.25 x 1 m tank, a 1 m/s wave of 0.5 m wavelength, 6 cm, 1 Hz.
"""

import argparse
import math
import os
import sys

import numpy as np

import spume

L, H, W = 2.0, 0.25, 1.0          # tank (m)
V0, Y0, LAMBDA0, F0 = 1.0, 0.06, 0.5, 1.0  # Eq. 17: wave speed, amplitude, wavelength, frequency
BEND = 1.0                         # the crest bends along z by BEND sin(2 pi z / W)


def lattice(n):
    """The particles' lattice places (x0, s, z0): s in (0, 1) is the height as a share of the column."""
    c = (n / (L * H * W)) ** (1.0 / 3.0)
    nx, ny, nz = (max(1, round(e * c)) for e in (L, H, W))
    iz, iy, ix = np.meshgrid(np.arange(nz), np.arange(ny), np.arange(nx), indexing="ij")
    x0 = (ix.ravel() + 0.5) / nx * L
    s = (iy.ravel() + 0.5) / ny
    z0 = (iz.ravel() + 0.5) / nz * W
    return x0.astype(np.float32), s.astype(np.float32), z0.astype(np.float32)


def wave(x0, s, z0, t):
    """Eq. 17 in 3D: positions and velocities (float32, n x 3) at time t."""
    k, om = 2.0 * math.pi / LAMBDA0, 2.0 * math.pi * F0
    x = np.mod(x0 + V0 * t, L)
    ph = k * x + BEND * np.sin(2.0 * math.pi * z0 / W)
    eta = Y0 * np.sin(ph) * math.cos(om * t)
    deta = Y0 * (k * V0 * np.cos(ph) * math.cos(om * t) - om * np.sin(ph) * math.sin(om * t))
    pos = np.stack([x, s * (H + eta), z0], axis=1).astype(np.float32)
    vel = np.stack([np.full_like(x, V0), s * deta, np.zeros_like(x)], axis=1).astype(np.float32)
    return pos, vel


def write_foam_ply(path, positions, kinds):
    with open(path, "w") as f:
        f.write("ply\nformat ascii 1.0\ncomment spume foam on host water\n")
        f.write("element vertex %d\nproperty float x\nproperty float y\nproperty float z\n"
                "property uchar kind\nend_header\n" % len(positions))
        for p, k in zip(positions, kinds):
            f.write("%.6f %.6f %.6f %d\n" % (p[0], p[1], p[2], k))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--frames", type=int, default=60)
    ap.add_argument("--particles", type=int, default=40000)
    ap.add_argument("--out", default="out/host_wave")
    a = ap.parse_args(argv)
    os.makedirs(a.out, exist_ok=True)
    fps = 60.0
    sim = spume.Simulation(domain_max=(L, 2.0 * H, W), cell_size=1.0 / 24.0,
                           water_source="host", worker_count=2, max_water_particles=4 * a.particles)
    sim.set_camera(spume.Camera.look_at(eye=(1.0, 0.9, 2.4), target=(1.0, 0.15, 0.5),
                                        fov_y=math.radians(45.0), width=400, height=300))
    x0, s, z0 = lattice(a.particles)
    ids = np.arange(len(x0), dtype=np.uint64)  # stable: angular momentum rides with them
    counts = []
    for frame in range(1, a.frames + 1):
        pos, vel = wave(x0, s, z0, frame / fps)
        sim.set_water_particles(pos, vel, ids=ids)
        sim.step(1.0 / fps)
        foam = sim.foam(copy=True)
        counts.append(len(foam))
        write_foam_ply(os.path.join(a.out, "foam_%04d.ply" % frame), foam.positions, foam.kinds)
        print("frame %d: %d water, %d foam" % (frame, len(pos), len(foam)))
    sim.close()
    return counts


if __name__ == "__main__":
    main()
    sys.exit(0)
