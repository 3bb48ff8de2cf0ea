"""Rewrites a water cache with the `plyfile` package (not spume), for tests/foam_cache.rs: the
Houdini/Blender-style dialect that `spume foam` must read as well as its own.

Usage: python3 plyfile_convert.py IN_DIR OUT_DIR

Reads IN_DIR/water_NNNN.ply (spume's binary little-endian float, vx vy vz, uint id) and writes
OUT_DIR/fluid.NNNN.ply: ASCII, float64 x y z, velocity_x velocity_y velocity_z, int32 id.
"""

import glob
import os
import sys

import numpy as np
from plyfile import PlyData, PlyElement


def main(src, dst):
    os.makedirs(dst, exist_ok=True)
    files = sorted(glob.glob(os.path.join(src, "water_*.ply")))
    if not files:
        sys.exit("no water_*.ply in %s" % src)
    for path in files:
        v = PlyData.read(path)["vertex"]
        frame = int(os.path.basename(path)[len("water_"):-len(".ply")])
        out = np.empty(len(v.data), dtype=[
            ("x", "f8"), ("y", "f8"), ("z", "f8"),
            ("velocity_x", "f8"), ("velocity_y", "f8"), ("velocity_z", "f8"), ("id", "i4")])
        for a, b in (("x", "x"), ("y", "y"), ("z", "z"),
                     ("velocity_x", "vx"), ("velocity_y", "vy"), ("velocity_z", "vz")):
            out[a] = v[b].astype("f8")
        out["id"] = v["id"].astype("i4")
        PlyData([PlyElement.describe(out, "vertex")], text=True,
                comments=["converted by plyfile"]).write(
            os.path.join(dst, "fluid.%d.ply" % frame))


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
