"""Writes water caches with the `plyfile` package (not spume), for tests/ply_plyfile.rs.

Usage: python3 plyfile_cache.py OUT_DIR

For each dialect writes OUT_DIR/NAME.ply and OUT_DIR/NAME.expected.txt: the vertex count on the
first line, then one line per vertex, `x y z vx vy vz` and the id if the file has one, each value
as Python's repr of the number stored (exact for float32 and float64 alike).
"""

import os
import sys

import numpy as np
from plyfile import PlyData, PlyElement


def faces(n_faces, n_vertices, rng):
    """A face element with a variable-length list property (uchar count, int indices)."""
    lengths = rng.integers(0, 6, size=n_faces)
    face = np.empty(n_faces, dtype=[("vertex_indices", "O"), ("flags", "u1")])
    face["vertex_indices"] = [
        rng.integers(0, max(n_vertices, 1), size=k).astype("i4") for k in lengths
    ]
    face["flags"] = rng.integers(0, 256, size=n_faces)
    return PlyElement.describe(
        face, "face", val_types={"vertex_indices": "i4"}, len_types={"vertex_indices": "u1"}
    )


def write(out_dir, name, vertex, names, id_name, face_first, text, byte_order, rng):
    v = PlyElement.describe(vertex, "vertex")
    f = faces(7, len(vertex), rng)
    elements = [f, v] if face_first else [v, f]
    PlyData(
        elements,
        text=text,
        byte_order=byte_order,
        comments=["written by plyfile for spume's tests", "second comment"],
        obj_info=["tool plyfile"],
    ).write(os.path.join(out_dir, name + ".ply"))
    with open(os.path.join(out_dir, name + ".expected.txt"), "w") as out:
        out.write(f"{len(vertex)}\n")
        for row in vertex:
            values = [repr(float(row[k])) for k in names]
            if id_name:
                values.append(str(int(row[id_name])))
            out.write(" ".join(values) + "\n")


def main():
    out_dir = sys.argv[1]
    os.makedirs(out_dir, exist_ok=True)
    rng = np.random.default_rng(20240611)

    # 1. binary_little_endian, float32 x y z vx vy vz, int32 id, an unused uchar, faces after.
    n = 5000
    vertex = np.empty(
        n,
        dtype=[
            ("x", "<f4"), ("y", "<f4"), ("z", "<f4"),
            ("red", "u1"),
            ("vx", "<f4"), ("vy", "<f4"), ("vz", "<f4"),
            ("id", "<i4"),
        ],
    )
    for k in ("x", "y", "z"):
        vertex[k] = rng.uniform(-10, 10, n)
    for k in ("vx", "vy", "vz"):
        vertex[k] = rng.normal(0, 3, n)
    vertex["red"] = rng.integers(0, 256, n)
    vertex["id"] = rng.permutation(n) * 400_000
    vertex["id"][0] = 2**31 - 1
    write(out_dir, "le_float32", vertex, ["x", "y", "z", "vx", "vy", "vz"], "id",
          False, False, "<", rng)

    # 2. ascii, float64 x y z velocity_x velocity_y velocity_z, no id, faces before the vertices.
    n = 300
    names = ["x", "y", "z", "velocity_x", "velocity_y", "velocity_z"]
    vertex = np.empty(n, dtype=[(k, "f8") for k in names])
    for k in names:
        vertex[k] = rng.normal(0, 1, n) * 10.0 ** rng.integers(-6, 6, n)
    vertex["x"][0] = 0.1
    vertex["y"][0] = -0.0
    write(out_dir, "ascii_float64", vertex, names, None, True, True, "=", rng)

    # 3. binary_big_endian, float64 positions, float32 v_x v_y v_z, uint16 pid, faces before.
    n = 1000
    vertex = np.empty(
        n,
        dtype=[
            ("pid", ">u2"),
            ("x", ">f8"), ("y", ">f8"), ("z", ">f8"),
            ("v_x", ">f4"), ("v_y", ">f4"), ("v_z", ">f4"),
        ],
    )
    for k in ("x", "y", "z", "v_x", "v_y", "v_z"):
        vertex[k] = rng.uniform(-1, 1, n)
    vertex["pid"] = np.arange(n) * 65
    write(out_dir, "be_float64", vertex, ["x", "y", "z", "v_x", "v_y", "v_z"], "pid",
          True, False, ">", rng)


if __name__ == "__main__":
    main()
