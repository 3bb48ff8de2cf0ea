"""Headless test of the spume foam add-on: bake 10 frames of dam-break (size tiny) through Blender's
active camera and check each frame's object against an independent spume run.

    pip install bpy ./bindings/python pytest && python -m pytest bindings/blender/tests
    blender -b --python-exit-code 1 --python bindings/blender/tests/test_bake.py   # Blender's own

SPUME_BLENDER_SCENE / SPUME_BLENDER_SIZE pick another scene file and size.
"""

import math
import os
import sys

import bpy
from bpy_extras.object_utils import world_to_camera_view
from mathutils import Vector

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.normpath(os.path.join(HERE, "..", "..", ".."))
sys.path.insert(0, os.path.join(REPO, "bindings", "blender"))

import numpy as np  # noqa: E402  (Blender's bundled numpy, or the wheel's dependency)
import spume  # noqa: E402
import spume_foam  # noqa: E402

SCENE = os.environ.get("SPUME_BLENDER_SCENE", os.path.join(REPO, "scenes", "dam-break.toml"))
SIZE = os.environ.get("SPUME_BLENDER_SIZE", "tiny")
FRAMES = 10
# dam-break's [camera] (spume, Y-up) and viewport of [size.tiny]
EYE, TARGET, FOV_Y, W, H = (0.5, 0.55, 1.6), (0.5, 0.12, 0.25), 45.0, 160, 120


def to_blender(p):
    x, y, z = p
    return Vector((x, -z, y))


def setup_scene():
    bpy.ops.wm.read_factory_settings(use_empty=True)
    try:
        spume_foam.unregister()
    except Exception:
        pass
    spume_foam.register()
    scene = bpy.context.scene
    scene.render.resolution_x, scene.render.resolution_y = W, H
    scene.render.resolution_percentage = 100
    scene.frame_start = 1
    data = bpy.data.cameras.new("cam")
    data.sensor_fit = "VERTICAL"
    data.angle_y = math.radians(FOV_Y)
    data.clip_start, data.clip_end = 0.1, 100.0
    cam = bpy.data.objects.new("cam", data)
    scene.collection.objects.link(cam)
    eye, target = to_blender(EYE), to_blender(TARGET)
    cam.location = eye
    cam.rotation_euler = (target - eye).to_track_quat("-Z", "Y").to_euler()
    return scene, cam


def test_no_camera_fails_loudly():
    scene, cam = setup_scene()
    scene.camera = None
    s = scene.spume_foam
    s.source, s.scene_file, s.size, s.frames = "FILE", SCENE, SIZE, 1
    try:  # an ERROR report raises in the background (and shows in the UI otherwise)
        ret = bpy.ops.spume.bake_foam()
    except RuntimeError as e:
        assert "no active camera" in str(e), e
    else:
        assert ret == {"CANCELLED"}, ret
    assert bpy.data.collections.get(spume_foam.COLLECTION) is None


def test_camera_conventions():
    """spume sees through Blender's camera as Blender does: a spume point projects through the
    add-on's camera to the pixel Blender's own world_to_camera_view gives for its Blender point,
    and to the pixel of spume's look_at camera of the scene file."""
    scene, cam = setup_scene()
    scene.camera = cam
    view, proj, w, h = spume_foam.camera_matrices(scene, bpy.context.evaluated_depsgraph_get())
    assert (w, h) == (W, H)
    ours = spume_foam.spume_camera(spume, view, proj, w, h)
    theirs = spume.Camera.look_at(EYE, TARGET, fov_y=math.radians(FOV_Y), width=W, height=H)
    for p in [(0.5, 0.12, 0.25), (0.0, 0.0, 0.0), (1.0, 0.5, 0.5), (0.2, 0.4, 0.1), (0.9, 0.0, 0.4)]:
        px, py, depth = ours.project(p)
        b = world_to_camera_view(scene, cam, to_blender(p))  # x, y from the bottom (0..1), depth
        assert abs(px - b.x * W) < 1e-3 and abs(py - (1.0 - b.y) * H) < 1e-3, (p, px, py, b)
        assert abs(depth - b.z) < 1e-4, (p, depth, b.z)
        qx, qy, qd = theirs.project(p)
        assert abs(px - qx) < 1e-2 and abs(py - qy) < 1e-2 and abs(depth - qd) < 1e-4, p


def test_bake_matches_spume():
    scene, cam = setup_scene()
    scene.camera = cam
    s = scene.spume_foam
    s.source, s.scene_file, s.size, s.frames = "FILE", SCENE, SIZE, FRAMES
    assert bpy.ops.spume.bake_foam() == {"FINISHED"}
    coll = bpy.data.collections[spume_foam.COLLECTION]
    objs = sorted(coll.objects, key=lambda o: o["spume_frame"])
    assert [o["spume_frame"] for o in objs] == list(range(1, FRAMES + 1))

    # The steps, computed here from the file's [run] (fps 30, dt 0.006: 6 steps a frame).
    import tomllib
    with open(SCENE, "rb") as f:
        doc = tomllib.load(f)
    run = dict(doc.get("run", {}), **{k: v for k, v in doc["size"][SIZE].items()
                                        if k in ("fps", "dt")})
    steps = math.ceil((1.0 / run["fps"]) / run["dt"])
    dt = 1.0 / run["fps"] / steps
    assert coll["spume_steps_per_frame"] == steps and abs(coll["spume_dt"] - dt) < 1e-9

    counts = []
    with spume.Simulation.from_scene_file(SCENE, size=SIZE) as sim:
        for i, obj in enumerate(objs):
            mesh = obj.data
            n = len(mesh.vertices)
            view = np.array(obj["spume_view"], dtype=np.float64).reshape(4, 4)
            proj = np.array(obj["spume_projection"], dtype=np.float64).reshape(4, 4)
            sim.set_camera(spume.Camera(view=view, projection=proj, viewport_width=W,
                                        viewport_height=H))
            for _ in range(steps):
                sim.step(dt)
            foam = sim.foam(copy=True)
            assert n == foam.count == obj["spume_foam_count"], (i, n, foam.count)
            counts.append(n)
            co = np.empty(3 * n, dtype=np.float32)
            mesh.vertices.foreach_get("co", co)
            p = np.asarray(foam.positions).reshape(n, 3)
            assert np.allclose(co.reshape(n, 3), np.stack([p[:, 0], -p[:, 2], p[:, 1]], 1))
            for name, dtype, want in (("kind", "INT", foam.kinds),
                                      ("lifetime", "FLOAT", foam.lifetimes),
                                      ("angular_speed", "FLOAT", foam.angular_speeds)):
                a = mesh.attributes[name]
                assert (a.domain, a.data_type) == ("POINT", dtype) and len(a.data) == n
                got = np.empty(n, dtype=np.int32 if dtype == "INT" else np.float32)
                a.data.foreach_get("value", got)
                assert np.array_equal(got, np.asarray(want).astype(got.dtype)), name
                if name == "kind":
                    assert ((got >= 0) & (got <= 3)).all()
    assert max(counts) > 0, "no foam in %d frames: the test checks nothing" % FRAMES

    # The object of the current frame only is shown (keyframed visibility).
    for i in (0, 4, FRAMES - 1):
        scene.frame_set(scene.frame_start + i)
        shown = [o["spume_frame"] for o in objs if not o.hide_viewport and not o.hide_render]
        assert shown == [i + 1], (i, shown)
    print("spume foam counts per frame:", counts)


if __name__ == "__main__":  # blender -b --python test_bake.py (no pytest needed)
    failed = 0
    for name, fn in sorted(globals().items()):
        if name.startswith("test_") and callable(fn):
            try:
                fn()
                print("PASS", name)
            except Exception:
                import traceback
                traceback.print_exc()
                print("FAIL", name)
                failed += 1
    if failed:
        sys.exit(1)
