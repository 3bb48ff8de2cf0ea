"""spume foam for Blender: bake a spume scene (a preset or a scene file) into one point-cloud
object per frame, seen through Blender's active camera.

Coordinates: spume scenes are Y-up, Blender is Z-up. A spume point (x, y, z) is the Blender point
(x, -z, y) (a +90 degree turn about X, TO_BLENDER below): the domain [0, max] lands on
x in [0, max_x], y in [-max_z, 0], z in [0, max_y], upright. The camera spume gets is Blender's
own: view = camera.matrix_world.inverted() @ TO_BLENDER (so spume's Y-up world goes through the
same turn first) and projection = camera.calc_matrix_camera(depsgraph, x, y, scale_x, scale_y)
(OpenGL clip depth -1..1, spume's default), with the render resolution (times its percentage) as
the viewport; both read at each frame, so an animated camera is followed.

Frames: the object of frame i (0-based) is shown at Blender frame frame_start + i and holds the
foam after i + 1 frames of simulated time (1 / fps of the scene file's [run], or of Blender's
render fps), each frame in ceil(frame_time / run.dt) equal steps unless Substeps is set.
Visibility is keyframed (hide_viewport, hide_render), so the bake plays and renders without this
add-on. Each mesh has vertices only, with point attributes kind (INT, spume.FOAM_KIND_*: 0 spray,
1 wave, 2 surface, 3 bubble), lifetime (FLOAT, s) and angular_speed (FLOAT, rad/s); a Geometry
Nodes modifier (Mesh to Points) makes them visible and renderable.
"""

bl_info = {
    "name": "spume foam",
    "author": "spume",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "3D Viewport > Sidebar > spume",
    "description": "Bake spume's turbulent foam into point clouds (kind, lifetime, angular_speed)",
    "category": "Physics",
}

import glob
import math
import os
import sys
import time

import bpy
from bpy.props import BoolProperty, EnumProperty, FloatProperty, IntProperty, StringProperty
from mathutils import Matrix

ADDON = __name__
COLLECTION = "spume foam"
NODE_GROUP = "spume foam points"

# spume world (Y-up) -> Blender world (Z-up): (x, y, z) -> (x, -z, y).
TO_BLENDER = Matrix(((1.0, 0.0, 0.0, 0.0), (0.0, 0.0, -1.0, 0.0), (0.0, 1.0, 0.0, 0.0),
                     (0.0, 0.0, 0.0, 1.0)))
MAX_STEPS_PER_FRAME = 100_000  # as the spume command (src/scene/mod.rs)


# ---------------------------------------------------------------------------------------------
# Finding spume and its scenes


def _prefs():
    addon = bpy.context.preferences.addons.get(ADDON)
    return addon.preferences if addon else None


def import_spume():
    """The spume module: installed in Blender's Python, or from the preferences' path (a
    bindings/python directory) with its library (SPUME_LIBRARY). Raises ImportError saying how."""
    prefs = _prefs()
    if prefs is not None and prefs.library_path and "spume" not in sys.modules:
        os.environ["SPUME_LIBRARY"] = bpy.path.abspath(prefs.library_path)
    if prefs is not None and prefs.package_path:
        path = os.path.abspath(bpy.path.abspath(prefs.package_path))
        if path not in sys.path:
            sys.path.insert(0, path)
    try:
        import spume
    except Exception as e:  # ImportError, or OSError from the library
        raise ImportError(
            "spume is not importable from Blender's Python (%s): install it with "
            "`%s -m pip install ./bindings/python` from a spume checkout, or set the add-on's "
            "preferences (a bindings/python directory and the path to libspume.so): %s"
            % (sys.executable, sys.executable, e)) from e
    return spume


def scenes_dirs():
    """Where presets (scene files) are looked for: the preferences' folder, $SPUME_SCENES, the
    checkout this add-on sits in, the checkout the spume package was imported from."""
    dirs = []
    prefs = _prefs()
    if prefs is not None and prefs.scenes_path:
        dirs.append(bpy.path.abspath(prefs.scenes_path))
    if os.environ.get("SPUME_SCENES"):
        dirs.append(os.environ["SPUME_SCENES"])
    here = os.path.dirname(os.path.realpath(__file__))
    dirs.append(os.path.join(here, "..", "..", "..", "scenes"))  # bindings/blender/spume_foam
    mod = sys.modules.get("spume")
    if mod is not None and getattr(mod, "__file__", None):
        dirs.append(os.path.join(os.path.dirname(os.path.realpath(mod.__file__)), "..", "..", "..",
                                 "scenes"))
    seen, out = set(), []
    for d in dirs:
        d = os.path.normpath(os.path.abspath(d))
        if d not in seen and os.path.isdir(d):
            seen.add(d)
            out.append(d)
    return out


def presets():
    """{name: path} of the *.toml files in the first scenes folder that has any."""
    for d in scenes_dirs():
        found = {os.path.splitext(os.path.basename(p))[0]: p
                 for p in sorted(glob.glob(os.path.join(d, "*.toml")))}
        if found:
            return found
    return {}


_preset_items = []  # Blender wants the enum item strings kept alive


def _preset_enum(self, context):
    global _preset_items
    _preset_items = [(n, n, p) for n, p in presets().items()] or [
        ("NONE", "(no scenes folder found)", "Set the scenes folder in the add-on preferences")]
    return _preset_items


def scene_path(settings):
    """The scene file the settings name (ValueError saying what is missing)."""
    if settings.source == "FILE":
        path = bpy.path.abspath(settings.scene_file)
        if not settings.scene_file or not os.path.isfile(path):
            raise ValueError("spume: scene file %r not found" % settings.scene_file)
        return path
    found = presets()
    if settings.preset not in found:
        raise ValueError("spume: preset %r not found (scenes folders: %s); set the scenes folder "
                         "in the add-on preferences or pick a scene file"
                         % (settings.preset, ", ".join(scenes_dirs()) or "none"))
    return found[settings.preset]


def run_settings(path, size):
    """(fps, dt, frames) of the scene file's [run] with its [size.NAME] overrides."""
    try:
        import tomllib
    except ImportError:  # Python < 3.11 (Blender 3.x/4.0 builds with 3.10): tomli, else say so
        try:
            import tomli as tomllib
        except ImportError:
            raise ValueError("spume: reading the scene's [run] needs Python 3.11's tomllib or "
                             "`pip install tomli` in Blender's Python") from None
    with open(path, "rb") as f:
        doc = tomllib.load(f)
    run, sized = doc.get("run", {}), {}
    if size:
        if size not in doc.get("size", {}):
            raise ValueError("spume: %s has no [size.%s] (sizes: %s)"
                             % (path, size, ", ".join(doc.get("size", {})) or "none"))
        sized = doc["size"][size]
    fps = float(sized.get("fps", run.get("fps", 30.0)))
    dt = float(sized.get("dt", run.get("dt", 1.0 / 60.0)))
    frames = int(sized.get("frames", run.get("frames", 120)))
    return fps, dt, frames


def steps_per_frame(frame_time, dt, substeps=0):
    """(steps, step dt) for one frame: ceil(frame_time / dt) equal steps, or `substeps`."""
    n = substeps if substeps > 0 else max(1, math.ceil(frame_time / dt - 1e-9))
    n = min(n, MAX_STEPS_PER_FRAME)
    return n, frame_time / n


# ---------------------------------------------------------------------------------------------
# The camera


def camera_matrices(scene, depsgraph):
    """(view, projection, width, height) for spume from the scene's active camera, as 4x4 rows
    (view from spume's Y-up world; OpenGL projection)."""
    cam = scene.camera
    if cam is None:
        raise ValueError("spume: the scene has no active camera (Scene > Camera)")
    r = scene.render
    width = max(1, int(r.resolution_x * r.resolution_percentage / 100))
    height = max(1, int(r.resolution_y * r.resolution_percentage / 100))
    ev = cam.evaluated_get(depsgraph)
    view = ev.matrix_world.inverted() @ TO_BLENDER
    proj = ev.calc_matrix_camera(depsgraph, x=width, y=height, scale_x=r.pixel_aspect_x,
                                 scale_y=r.pixel_aspect_y)
    return ([list(row) for row in view], [list(row) for row in proj], width, height)


def spume_camera(spume, view, proj, width, height):
    return spume.Camera(view=view, projection=proj, matrix_layout=spume.MATRIX_LAYOUT_TRANSPOSED,
                        clip_depth=spume.CLIP_DEPTH_NEG_ONE_TO_ONE, viewport_width=width,
                        viewport_height=height)


# ---------------------------------------------------------------------------------------------
# The objects


def _points_group():
    """A Geometry Nodes group: Mesh to Points with a Radius input (the points carry the
    attributes)."""
    ng = bpy.data.node_groups.get(NODE_GROUP)
    if ng is not None:
        return ng
    ng = bpy.data.node_groups.new(NODE_GROUP, "GeometryNodeTree")
    if hasattr(ng, "interface"):  # Blender 4.0+
        ng.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
        radius = ng.interface.new_socket("Radius", in_out="INPUT", socket_type="NodeSocketFloat")
        radius.default_value = 0.004
        ng.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    else:
        ng.inputs.new("NodeSocketGeometry", "Geometry")
        ng.inputs.new("NodeSocketFloat", "Radius").default_value = 0.004
        ng.outputs.new("NodeSocketGeometry", "Geometry")
    gin = ng.nodes.new("NodeGroupInput")
    gout = ng.nodes.new("NodeGroupOutput")
    m2p = ng.nodes.new("GeometryNodeMeshToPoints")
    gin.location, m2p.location, gout.location = (-300, 0), (0, 0), (300, 0)
    ng.links.new(gin.outputs[0], m2p.inputs["Mesh"])
    ng.links.new(gin.outputs[1], m2p.inputs["Radius"])
    ng.links.new(m2p.outputs["Points"], gout.inputs[0])
    return ng


def clear_bake(scene):
    """Removes the previous bake's collection, objects and meshes."""
    coll = bpy.data.collections.get(COLLECTION)
    if coll is None:
        return
    for obj in list(coll.objects):
        mesh = obj.data
        bpy.data.objects.remove(obj, do_unlink=True)
        if mesh is not None and mesh.users == 0:
            bpy.data.meshes.remove(mesh)
    bpy.data.collections.remove(coll)


def make_frame_object(coll, index, bl_frame, foam, radius):
    """One mesh object of vertices at the foam's positions (in Blender space) with point
    attributes kind, lifetime, angular_speed; visible at bl_frame only (keyframed)."""
    import numpy as np

    n = int(foam.count)
    name = "spume_foam_%04d" % bl_frame
    mesh = bpy.data.meshes.new(name)
    pos = np.asarray(foam.positions, dtype=np.float32).reshape(n, 3)
    co = np.empty((n, 3), dtype=np.float32)
    co[:, 0], co[:, 1], co[:, 2] = pos[:, 0], -pos[:, 2], pos[:, 1]  # Y-up -> Z-up
    mesh.vertices.add(n)
    mesh.vertices.foreach_set("co", co.ravel())
    for attr, kind, values in (
            ("kind", "INT", np.asarray(foam.kinds, dtype=np.int32)),
            ("lifetime", "FLOAT", np.asarray(foam.lifetimes, dtype=np.float32)),
            ("angular_speed", "FLOAT", np.asarray(foam.angular_speeds, dtype=np.float32))):
        a = mesh.attributes.new(attr, kind, "POINT")
        if n:
            a.data.foreach_set("value", values)
    mesh.update()
    obj = bpy.data.objects.new(name, mesh)
    coll.objects.link(obj)
    obj["spume_frame"] = index + 1
    obj["spume_foam_count"] = n
    if radius > 0:
        mod = obj.modifiers.new("spume points", "NODES")
        mod.node_group = ng = _points_group()
        if hasattr(ng, "interface"):
            ident = ng.interface.items_tree["Radius"].identifier
        else:
            ident = ng.inputs["Radius"].identifier
        mod[ident] = float(radius)
    # Visible at bl_frame only: hidden one frame before and after (booleans hold between keys).
    for f, hidden in ((bl_frame - 1, True), (bl_frame, False), (bl_frame + 1, True)):
        obj.hide_viewport = obj.hide_render = hidden
        obj.keyframe_insert("hide_viewport", frame=f)
        obj.keyframe_insert("hide_render", frame=f)
    return obj


# ---------------------------------------------------------------------------------------------
# Blender types


class SpumeFoamPreferences(bpy.types.AddonPreferences):
    bl_idname = ADDON

    package_path: StringProperty(
        name="spume package folder", subtype="DIR_PATH",
        description="A folder holding the spume package (a checkout's bindings/python), when "
                    "spume is not pip-installed in Blender's Python")
    library_path: StringProperty(
        name="libspume.so", subtype="FILE_PATH",
        description="The library for that package (SPUME_LIBRARY), e.g. target/release/"
                    "libspume.so")
    scenes_path: StringProperty(
        name="Scenes folder", subtype="DIR_PATH",
        description="Folder of scene files (*.toml) listed as presets (a checkout's scenes/)")

    def draw(self, context):
        col = self.layout.column()
        col.label(text="Best: %s -m pip install ./bindings/python" % os.path.basename(
            sys.executable))
        col.prop(self, "package_path")
        col.prop(self, "library_path")
        col.prop(self, "scenes_path")


class SpumeFoamSettings(bpy.types.PropertyGroup):
    source: EnumProperty(name="Scene", items=(
        ("PRESET", "Preset", "A scene file of the scenes folder"),
        ("FILE", "File", "A scene file (TOML)")), default="PRESET")
    preset: EnumProperty(name="Preset", items=_preset_enum)
    scene_file: StringProperty(name="Scene file", subtype="FILE_PATH")
    size: StringProperty(name="Size", default="tiny",
                         description="A [size.NAME] table of the scene file (tiny, preview, "
                                     "paper, ...); empty for the base values")
    frames: IntProperty(name="Frames", default=10, min=1, max=100000)
    substeps: IntProperty(name="Substeps", default=0, min=0, max=MAX_STEPS_PER_FRAME,
                          description="Steps per frame; 0: ceil(frame time / the scene's "
                                      "run.dt)")
    use_scene_fps: BoolProperty(
        name="Scene file fps", default=True,
        description="Frame time 1 / the scene file's run.fps (as the spume command); off: "
                    "Blender's render fps")
    point_radius: FloatProperty(
        name="Point radius", default=0.004, min=0.0, precision=4, unit="LENGTH",
        description="Radius of the Mesh to Points modifier (0: no modifier, bare vertices)")


class SPUME_OT_bake(bpy.types.Operator):
    """Bake spume foam: one point-cloud object per frame, seen through the active camera"""
    bl_idname = "spume.bake_foam"
    bl_label = "Bake foam"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        scene = context.scene
        s = scene.spume_foam
        try:
            spume = import_spume()
            path = scene_path(s)
            size = s.size.strip() or None
            fps, run_dt, _ = run_settings(path, size)
            if not s.use_scene_fps:
                fps = scene.render.fps / scene.render.fps_base
            steps, dt = steps_per_frame(1.0 / fps, run_dt, s.substeps)
            if scene.camera is None:
                raise ValueError("spume: the scene has no active camera (Scene > Camera)")
            sim = spume.Simulation.from_scene_file(path, size=size)
        except (ImportError, ValueError, OSError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        except Exception as e:  # spume.SpumeError: names the file, line and field
            self.report({"ERROR"}, "spume: %s" % e)
            return {"CANCELLED"}

        t0 = time.perf_counter()
        clear_bake(scene)
        coll = bpy.data.collections.new(COLLECTION)
        scene.collection.children.link(coll)
        coll["spume_scene"] = path
        coll["spume_size"] = size or ""
        coll["spume_fps"] = fps
        coll["spume_steps_per_frame"] = steps
        coll["spume_dt"] = dt
        frame0 = scene.frame_current
        wm = context.window_manager
        wm.progress_begin(0, s.frames)
        counts = []
        try:
            with sim:
                for i in range(s.frames):
                    bl_frame = scene.frame_start + i
                    scene.frame_set(bl_frame)
                    view, proj, w, h = camera_matrices(scene, context.evaluated_depsgraph_get())
                    sim.set_camera(spume_camera(spume, view, proj, w, h))
                    for _ in range(steps):
                        sim.step(dt)
                    obj = make_frame_object(coll, i, bl_frame, sim.foam(copy=True),
                                            s.point_radius)
                    obj["spume_view"] = [x for row in view for x in row]
                    obj["spume_projection"] = [x for row in proj for x in row]
                    obj["spume_viewport"] = [w, h]
                    counts.append(int(obj["spume_foam_count"]))
                    wm.progress_update(i + 1)
        except Exception as e:
            self.report({"ERROR"}, "spume: bake stopped at frame %d: %s" % (len(counts) + 1, e))
            return {"CANCELLED"}
        finally:
            wm.progress_end()
            scene.frame_set(frame0)
        self.report({"INFO"}, "spume: %d frames (%d steps of %.4f s each) in %.1f s, foam %d..%d"
                    % (len(counts), steps, dt, time.perf_counter() - t0, min(counts),
                       max(counts)))
        return {"FINISHED"}


class SPUME_PT_panel(bpy.types.Panel):
    bl_label = "spume foam"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "spume"

    def draw(self, context):
        layout = self.layout
        s = context.scene.spume_foam
        try:
            spume = import_spume()
            layout.label(text="spume %s" % spume.version())
        except ImportError:
            box = layout.box()
            box.alert = True
            box.label(text="spume not found", icon="ERROR")
            box.label(text="pip install ./bindings/python into Blender's Python,")
            box.label(text="or set the add-on preferences")
        layout.prop(s, "source", expand=True)
        if s.source == "PRESET":
            layout.prop(s, "preset")
        else:
            layout.prop(s, "scene_file")
        layout.prop(s, "size")
        layout.prop(s, "frames")
        layout.prop(s, "substeps")
        layout.prop(s, "use_scene_fps")
        layout.prop(s, "point_radius")
        if context.scene.camera is None:
            layout.label(text="No active camera", icon="ERROR")
        layout.operator(SPUME_OT_bake.bl_idname, icon="MOD_FLUIDSIM")


CLASSES = (SpumeFoamPreferences, SpumeFoamSettings, SPUME_OT_bake, SPUME_PT_panel)


def register():
    for c in CLASSES:
        bpy.utils.register_class(c)
    bpy.types.Scene.spume_foam = bpy.props.PointerProperty(type=SpumeFoamSettings)


def unregister():
    del bpy.types.Scene.spume_foam
    for c in reversed(CLASSES):
        bpy.utils.unregister_class(c)
