"""spume: turbulent foam on FLIP water, Python bindings of the C API (include/spume.h) via ctypes."""

# The library is found from $SPUME_LIBRARY (a path to libspume.so), else next to this package
# (where `pip install ./bindings/python` puts it), else ctypes.util.find_library("spume"); else
# the import fails naming each place. numpy (a dependency of the pip package, optional from
# source): water()/foam()/baseline_foam() give read-only numpy arrays that VIEW the library's
# memory (zero-copy; valid until the next call that changes the simulation; pass copy=True for
# owned copies); copy_foam() and screen_map() give arrays the library copied into (the C API
# copies those); without numpy (or with SPUME_NO_NUMPY=1 in the environment) lists of tuples.
# Host-fed water (Simulation(water_source="host"), set_water_particles) takes numpy arrays without
# copying them when they are already float32 (N, 3) (uint64 (N,) for ids) and C-contiguous, and
# lists of (x, y, z) triples with or without numpy.

import collections
import ctypes
import ctypes.util
import math
import numbers
import operator
import os
import sys
import threading
import traceback

__all__ = [
    "Simulation", "Camera", "SpumeError", "StaleViewError", "WaterView", "FoamView",
    "FoamRecord", "version", "abi_version", "status_name", "HAVE_NUMPY", "LIBRARY_PATH",
]

if os.environ.get("SPUME_NO_NUMPY", "") not in ("", "0"):
    _np = None
else:
    try:
        import numpy as _np
    except ImportError:
        _np = None

HAVE_NUMPY = _np is not None
"""True when numpy is used for buffer accessors (importable and SPUME_NO_NUMPY not set)."""

# ---------------------------------------------------------------------------------------------
# Constants (the header's SPUME_* defines, without the prefix)

ABI_VERSION = 2
MATRIX_LAYOUT_DEFAULT = 0
MATRIX_LAYOUT_TRANSPOSED = 1
CLIP_DEPTH_NEG_ONE_TO_ONE = 0
CLIP_DEPTH_ZERO_TO_ONE = 1
CLIP_DEPTH_ONE_TO_ZERO = 2
CAMERA_NDC_Y_DOWN = 1
TRANSFER_FLIP_PIC = 0
TRANSFER_APIC = 1
WATER_SOURCE_SIMULATED = 0
WATER_SOURCE_HOST = 1
PRESSURE_PRECONDITIONER_MULTIGRID = 0
PRESSURE_PRECONDITIONER_MIC0 = 1
EMITTER_SHAPE_BOX = 0
EMITTER_SHAPE_SPHERE = 1
EMITTER_SHAPE_CYLINDER = 2
FORCE_FIELD_VORTEX = 0
FORCE_FIELD_ATTRACTOR = 1
FOAM_KIND_SPRAY = 0
FOAM_KIND_WAVE = 1
FOAM_KIND_SURFACE = 2
FOAM_KIND_BUBBLE = 3
LOG_ERROR = 1
LOG_WARNING = 2
SCREEN_MAP_DEPTH = 0
SCREEN_MAP_ACCELERATION = 1
SCREEN_MAP_CURVATURE = 2
SCREEN_MAP_CANDIDATES = 3
OK = 0
ERR_NULL_ARGUMENT = 1
ERR_INVALID_ARGUMENT = 2
ERR_ABI_MISMATCH = 3
ERR_NOT_FOUND = 4
ERR_CAPACITY_EXCEEDED = 5
ERR_BUFFER_TOO_SMALL = 6
ERR_IO = 7
ERR_PANICKED = 8
ERR_POISONED = 9
ERR_NUMERICAL = 10

# ---------------------------------------------------------------------------------------------
# Structs: field order and types exactly as in include/spume.h

_f3 = ctypes.c_float * 3
_f16 = ctypes.c_float * 16
_u32 = ctypes.c_uint32
_u64 = ctypes.c_uint64
_sz = ctypes.c_size_t
_flt = ctypes.c_float
_dbl = ctypes.c_double
_pf = ctypes.POINTER(ctypes.c_float)
_pu32 = ctypes.POINTER(ctypes.c_uint32)
_pu64 = ctypes.POINTER(ctypes.c_uint64)

LogFn = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_uint32, ctypes.c_char_p)
"""SpumeLogFn: void (*)(void *user_data, uint32_t level, const char *message)."""


class _Struct(ctypes.Structure):
    """Base of the mirrored C structs: repr and as_dict."""

    def as_dict(self):
        """The fields as a dict (arrays as tuples)."""
        out = {}
        for name, _ in self._fields_:
            v = getattr(self, name)
            out[name] = tuple(v) if isinstance(v, ctypes.Array) else v
        return out

    def __repr__(self):
        return "%s(%s)" % (type(self).__name__,
                           ", ".join("%s=%r" % kv for kv in self.as_dict().items()))


class SimDesc(_Struct):
    """SpumeSimDesc."""
    _fields_ = [
        ("struct_size", _sz), ("abi_version", _u32), ("domain_min", _f3), ("domain_max", _f3),
        ("cell_size", _flt), ("gravity", _f3), ("worker_count", _u32), ("seed", _u64),
        ("max_water_particles", _u32), ("max_foam_particles", _u32), ("max_substeps", _u32),
        ("max_cfl", _flt), ("max_dt", _flt), ("flip_ratio", _flt), ("transfer", _u32),
        ("particles_per_cell", _u32), ("density", _flt), ("pressure_tolerance", _flt),
        ("max_pressure_iterations", _u32), ("reseed", _u32), ("particle_separation", _flt),
        ("angular_momentum", _u32), ("alpha", _flt), ("beta", _flt), ("gamma", _flt),
        ("inertia_k", _flt), ("projective_spacing", _flt), ("log_callback", LogFn),
        ("log_user_data", ctypes.c_void_p), ("curvature_iterations", _u32), ("spawn_rate", _flt),
        ("weber_min", _flt), ("weber_max", _flt), ("foam_lifetime", _flt),
        ("momentum_gain", _flt), ("max_screen_density", _u32), ("spray_drag", _flt),
        ("bubble_buoyancy", _flt), ("bubble_drag", _flt), ("cohesion", _flt),
        ("angular_support", _flt), ("angular_velocity_limit", _flt), ("compare_baseline", _u32),
        ("metrics", _u32), ("water_source", _u32), ("pressure_preconditioner", _u32),
        ("weber_length", _flt),
    ]


class EmitterDesc(_Struct):
    """SpumeEmitterDesc."""
    _fields_ = [
        ("struct_size", _sz), ("shape", _u32), ("half_extents", _f3), ("radius", _flt),
        ("half_height", _flt), ("transform", _f16), ("matrix_layout", _u32), ("velocity", _f3),
        ("rate", _flt), ("enabled", _u32),
    ]


class ForceFieldDesc(_Struct):
    """SpumeForceFieldDesc."""
    _fields_ = [
        ("struct_size", _sz), ("kind", _u32), ("center", _f3), ("axis", _f3), ("radius", _flt),
        ("swirl", _flt), ("inward", _flt), ("lift", _flt), ("ramp_start", _flt),
        ("ramp_duration", _flt), ("strength", _flt),
    ]


class CameraDesc(_Struct):
    """SpumeCameraDesc."""
    _fields_ = [
        ("struct_size", _sz), ("matrix_layout", _u32), ("clip_depth", _u32), ("flags", _u32),
        ("view", _f16), ("projection", _f16), ("viewport_width", _u32),
        ("viewport_height", _u32),
    ]


class FoamBuffer(_Struct):
    """SpumeFoamBuffer (borrowed pointers)."""
    _fields_ = [
        ("count", _sz), ("positions", _pf), ("velocities", _pf), ("lifetimes", _pf),
        ("kinds", _pu32), ("angular_speeds", _pf), ("ids", _pu64), ("generation", _u64),
    ]


class FoamParticle(_Struct):
    """SpumeFoamParticle (48 bytes)."""
    _fields_ = [
        ("position", _f3), ("velocity", _f3), ("lifetime", _flt), ("kind", _u32),
        ("angular_speed", _flt), ("reserved", _u32), ("id", _u64),
    ]


class WaterBuffer(_Struct):
    """SpumeWaterBuffer (borrowed pointers)."""
    _fields_ = [
        ("count", _sz), ("positions", _pf), ("velocities", _pf), ("angular_velocities", _pf),
        ("ids", _pu64), ("generation", _u64),
    ]


class WaterInput(_Struct):
    """SpumeWaterInput: the host's water for the next step (pointers, copied in by the call)."""
    _fields_ = [
        ("struct_size", _sz), ("abi_version", _u32), ("count", _sz), ("positions", _pf),
        ("velocities", _pf), ("ids", _pu64), ("forces", _pf), ("particle_radius", _flt),
    ]


class Stats(_Struct):
    """SpumeStats: what the last step did."""
    _fields_ = [
        ("struct_size", _sz), ("step", _u64), ("time", _dbl), ("water_count", _u32),
        ("foam_count", _u32), ("foam_spawned", _u32), ("foam_dissolved", _u32),
        ("substeps", _u32), ("cfl", _flt), ("cfl_limited", _u32), ("pressure_iterations", _u32),
        ("pressure_residual", _dbl), ("pressure_converged", _u32), ("water_emitted", _u32),
        ("water_killed", _u32), ("water_reseeded", _u32), ("water_thinned", _u32),
        ("water_refused", _u32), ("max_speed", _flt), ("ms_total", _flt), ("ms_sort", _flt),
        ("ms_transfer", _flt), ("ms_pressure", _flt), ("ms_extrapolate", _flt),
        ("ms_advect", _flt), ("ms_solids", _flt), ("ms_sources", _flt), ("ms_maps", _flt),
        ("ms_curvature", _flt), ("ms_candidates", _flt), ("ms_spawn", _flt),
        ("ms_foam_advect", _flt), ("ms_dissolve", _flt), ("foam_refused", _u32),
        ("foam_by_kind", _u32 * 4), ("ms_water", _flt), ("ms_angular", _flt),
        ("metrics_valid", _u32), ("foam_visible", _u32), ("foam_clark_evans_r", _flt),
        ("foam_slip_rms", _flt), ("foam_spread", _flt), ("foam_sector_ratio", _flt),
        ("foam_sectors", _u32 * 8), ("baseline_metrics_valid", _u32), ("baseline_count", _u32),
        ("baseline_by_kind", _u32 * 4), ("baseline_visible", _u32),
        ("baseline_clark_evans_r", _flt), ("baseline_slip_rms", _flt),
        ("baseline_spread", _flt), ("baseline_sector_ratio", _flt),
        ("baseline_sectors", _u32 * 8), ("foam_recycled", _u32),
    ]


class ScreenMap(_Struct):
    """SpumeScreenMap: the size of a screen map."""
    _fields_ = [("width", _u32), ("height", _u32), ("spacing", _flt)]


STRUCTS = {
    "SpumeSimDesc": SimDesc, "SpumeEmitterDesc": EmitterDesc,
    "SpumeForceFieldDesc": ForceFieldDesc, "SpumeCameraDesc": CameraDesc,
    "SpumeFoamBuffer": FoamBuffer, "SpumeFoamParticle": FoamParticle,
    "SpumeWaterBuffer": WaterBuffer, "SpumeWaterInput": WaterInput, "SpumeStats": Stats,
    "SpumeScreenMap": ScreenMap,
}
"""C struct name -> its ctypes mirror."""

# The declarations as the header spells them (C types, in order). The import check lays them
# out with the C rules (each member at its natural alignment; size rounded up to the largest)
# and compares with ctypes: a mistyped or misordered ctypes field fails the import. The ABI has
# no exported sizeof, so these sizes are computed, not asked from the library; the test compares
# them with a C compiler.
_HEADER_DECLS = {
    "SpumeSimDesc": """size_t struct_size; uint32_t abi_version; float domain_min[3];
        float domain_max[3]; float cell_size; float gravity[3]; uint32_t worker_count;
        uint64_t seed; uint32_t max_water_particles; uint32_t max_foam_particles;
        uint32_t max_substeps; float max_cfl; float max_dt; float flip_ratio; uint32_t transfer;
        uint32_t particles_per_cell; float density; float pressure_tolerance;
        uint32_t max_pressure_iterations; uint32_t reseed; float particle_separation;
        uint32_t angular_momentum; float alpha; float beta; float gamma; float inertia_k;
        float projective_spacing; SpumeLogFn log_callback; void *log_user_data;
        uint32_t curvature_iterations; float spawn_rate; float weber_min; float weber_max;
        float foam_lifetime; float momentum_gain; uint32_t max_screen_density;
        float spray_drag; float bubble_buoyancy; float bubble_drag; float cohesion;
        float angular_support; float angular_velocity_limit; uint32_t compare_baseline;
        uint32_t metrics; uint32_t water_source; uint32_t pressure_preconditioner;
        float weber_length;""",
    "SpumeEmitterDesc": """size_t struct_size; uint32_t shape; float half_extents[3];
        float radius; float half_height; float transform[16]; uint32_t matrix_layout;
        float velocity[3]; float rate; uint32_t enabled;""",
    "SpumeForceFieldDesc": """size_t struct_size; uint32_t kind; float center[3];
        float axis[3]; float radius; float swirl; float inward; float lift; float ramp_start;
        float ramp_duration; float strength;""",
    "SpumeCameraDesc": """size_t struct_size; uint32_t matrix_layout; uint32_t clip_depth;
        uint32_t flags; float view[16]; float projection[16]; uint32_t viewport_width;
        uint32_t viewport_height;""",
    "SpumeFoamBuffer": """size_t count; const float *positions; const float *velocities;
        const float *lifetimes; const uint32_t *kinds; const float *angular_speeds;
        const uint64_t *ids; uint64_t generation;""",
    "SpumeFoamParticle": """float position[3]; float velocity[3]; float lifetime;
        uint32_t kind; float angular_speed; uint32_t reserved; uint64_t id;""",
    "SpumeWaterBuffer": """size_t count; const float *positions; const float *velocities;
        const float *angular_velocities; const uint64_t *ids; uint64_t generation;""",
    "SpumeWaterInput": """size_t struct_size; uint32_t abi_version; size_t count;
        const float *positions; const float *velocities; const uint64_t *ids;
        const float *forces; float particle_radius;""",
    "SpumeStats": """size_t struct_size; uint64_t step; double time; uint32_t water_count;
        uint32_t foam_count; uint32_t foam_spawned; uint32_t foam_dissolved; uint32_t substeps;
        float cfl; uint32_t cfl_limited; uint32_t pressure_iterations; double pressure_residual;
        uint32_t pressure_converged; uint32_t water_emitted; uint32_t water_killed;
        uint32_t water_reseeded; uint32_t water_thinned; uint32_t water_refused; float max_speed;
        float ms_total; float ms_sort; float ms_transfer; float ms_pressure;
        float ms_extrapolate; float ms_advect; float ms_solids; float ms_sources;
        float ms_maps; float ms_curvature; float ms_candidates; float ms_spawn;
        float ms_foam_advect; float ms_dissolve; uint32_t foam_refused;
        uint32_t foam_by_kind[4]; float ms_water; float ms_angular; uint32_t metrics_valid;
        uint32_t foam_visible; float foam_clark_evans_r; float foam_slip_rms; float foam_spread;
        float foam_sector_ratio; uint32_t foam_sectors[8]; uint32_t baseline_metrics_valid;
        uint32_t baseline_count; uint32_t baseline_by_kind[4]; uint32_t baseline_visible;
        float baseline_clark_evans_r; float baseline_slip_rms; float baseline_spread;
        float baseline_sector_ratio; uint32_t baseline_sectors[8];
        uint32_t foam_recycled;""",
    "SpumeScreenMap": """uint32_t width; uint32_t height; float spacing;""",
}

_C_SCALARS = {
    "size_t": ctypes.c_size_t, "uint32_t": ctypes.c_uint32, "uint64_t": ctypes.c_uint64,
    "float": ctypes.c_float, "double": ctypes.c_double, "SpumeLogFn": ctypes.c_void_p,
    "pointer": ctypes.c_void_p,
}


def header_layout(name):
    """(size, [(field, offset)]) of a header struct by the C layout rules, nothing compiled."""
    offset, align_max, fields = 0, 1, []
    for decl in _HEADER_DECLS[name].split(";"):
        decl = " ".join(decl.split())
        if not decl:
            continue
        count = 1
        if decl.endswith("]"):
            decl, n = decl[:-1].split("[")
            count = int(n)
        if "*" in decl:
            ctype, field = "pointer", decl.split("*")[-1].strip()
        else:
            ctype, field = decl.rsplit(" ", 1)
        t = _C_SCALARS[ctype]
        align = ctypes.alignment(t)
        offset = (offset + align - 1) // align * align
        fields.append((field, offset))
        offset += ctypes.sizeof(t) * count
        align_max = max(align_max, align)
    return (offset + align_max - 1) // align_max * align_max, fields


def _check_layouts():
    """Raises ImportError if a ctypes struct differs from the header's layout."""
    for cname, cls in STRUCTS.items():
        size, fields = header_layout(cname)
        mine = [(n, getattr(cls, n).offset) for n, _ in cls._fields_]
        if ctypes.sizeof(cls) != size or mine != fields:
            raise ImportError(
                "spume: ctypes struct %s (sizeof %d, fields %r) does not match include/spume.h "
                "(sizeof %d, fields %r): fix bindings/python/spume/__init__.py"
                % (cname, ctypes.sizeof(cls), mine, size, fields))
    if ctypes.sizeof(FoamParticle) != 48:
        raise ImportError("spume: SpumeFoamParticle must be 48 bytes")


_check_layouts()

# ---------------------------------------------------------------------------------------------
# Loading the library


class LibraryNotFoundError(ImportError):
    """libspume could not be found or loaded."""


def _library_names():
    if sys.platform == "darwin":
        return ["libspume.dylib"]
    if sys.platform == "win32":
        return ["spume.dll", "libspume.dll"]
    return ["libspume.so", "libspume.so.0"]


def _load():
    tried = []
    env = os.environ.get("SPUME_LIBRARY")
    if env:
        if not os.path.isfile(env):
            raise LibraryNotFoundError(
                "spume: SPUME_LIBRARY=%r is not a file (point it at libspume.so, built by "
                "`cargo build --release` into target/release/)" % env)
        try:
            return ctypes.CDLL(os.path.abspath(env)), os.path.abspath(env)
        except OSError as e:
            raise LibraryNotFoundError("spume: cannot load SPUME_LIBRARY=%r: %s" % (env, e))
    tried.append("$SPUME_LIBRARY (not set)")
    here = os.path.dirname(os.path.abspath(__file__))
    for name in _library_names():
        p = os.path.join(here, name)
        tried.append(p)
        if os.path.isfile(p):
            try:
                return ctypes.CDLL(p), p
            except OSError as e:
                raise LibraryNotFoundError("spume: cannot load %r: %s" % (p, e))
    found = ctypes.util.find_library("spume")
    tried.append('ctypes.util.find_library("spume") (%s)' % (found or "nothing"))
    if found:
        try:
            return ctypes.CDLL(found), found
        except OSError as e:
            raise LibraryNotFoundError("spume: cannot load %r: %s" % (found, e))
    raise LibraryNotFoundError(
        "spume: libspume not found; tried " + "; ".join(tried) +
        ". Set SPUME_LIBRARY=/path/to/libspume.so or copy libspume.so next to " + __file__)


_lib, LIBRARY_PATH = _load()


def _fn(name, restype, *argtypes):
    f = getattr(_lib, name)
    f.restype = restype
    f.argtypes = list(argtypes)
    return f


_sim_p = ctypes.c_void_p
_P = ctypes.POINTER
_abi_version = _fn("spume_abi_version", _u32)
_version_string = _fn("spume_version_string", ctypes.c_char_p)
_status_name = _fn("spume_status_name", ctypes.c_char_p, _u32)
_last_error = _fn("spume_last_error", _sz, _sim_p, ctypes.c_char_p, _sz)
_sim_desc_init = _fn("spume_sim_desc_init", _u32, _P(SimDesc), _u32, _sz)
_sim_create = _fn("spume_sim_create", _u32, _P(SimDesc), _P(ctypes.c_void_p))
_sim_destroy = _fn("spume_sim_destroy", None, _sim_p)
_sim_create_from_scene_file = _fn("spume_sim_create_from_scene_file", _u32, ctypes.c_char_p,
                                  ctypes.c_char_p, _P(ctypes.c_void_p))
_sim_save = _fn("spume_sim_save", _u32, _sim_p, ctypes.c_char_p)
_sim_load = _fn("spume_sim_load", _u32, ctypes.c_char_p, _P(ctypes.c_void_p))
_add_fluid_box = _fn("spume_sim_add_fluid_box", _u32, _sim_p, _pf, _pf, _pf)
_add_solid_box = _fn("spume_sim_add_solid_box", _u32, _sim_p, _pf, _pf, _pu32)
_add_solid_sphere = _fn("spume_sim_add_solid_sphere", _u32, _sim_p, _pf, _flt, _pu32)
_add_solid_mesh = _fn("spume_sim_add_solid_mesh", _u32, _sim_p, _pf, _sz, _pu32, _sz, _pu32)
_set_solid_transform = _fn("spume_sim_set_solid_transform", _u32, _sim_p, _u32, _pf, _u32)
_remove_solid = _fn("spume_sim_remove_solid", _u32, _sim_p, _u32)
_emitter_desc_init = _fn("spume_emitter_desc_init", _u32, _P(EmitterDesc), _u32, _sz)
_add_emitter = _fn("spume_sim_add_emitter", _u32, _sim_p, _P(EmitterDesc), _pu32)
_set_emitter_transform = _fn("spume_sim_set_emitter_transform", _u32, _sim_p, _u32, _pf, _u32)
_set_emitter_enabled = _fn("spume_sim_set_emitter_enabled", _u32, _sim_p, _u32, _u32)
_remove_emitter = _fn("spume_sim_remove_emitter", _u32, _sim_p, _u32)
_add_kill_box = _fn("spume_sim_add_kill_box", _u32, _sim_p, _pf, _pf, _pu32)
_remove_kill_region = _fn("spume_sim_remove_kill_region", _u32, _sim_p, _u32)
_force_field_desc_init = _fn("spume_force_field_desc_init", _u32, _P(ForceFieldDesc), _u32, _sz)
_add_force_field = _fn("spume_sim_add_force_field", _u32, _sim_p, _P(ForceFieldDesc), _pu32)
_set_force_field = _fn("spume_sim_set_force_field", _u32, _sim_p, _u32, _P(ForceFieldDesc))
_remove_force_field = _fn("spume_sim_remove_force_field", _u32, _sim_p, _u32)
_set_gravity = _fn("spume_sim_set_gravity", _u32, _sim_p, _pf)
_camera_desc_init = _fn("spume_camera_desc_init", _u32, _P(CameraDesc), _u32, _sz)
_camera_look_at = _fn("spume_camera_look_at", _u32, _P(CameraDesc), _pf, _pf, _pf, _flt, _flt,
                      _flt, _u32, _u32)
_set_projection_matrix = _fn("spume_sim_set_projection_matrix", _u32, _sim_p, _P(CameraDesc))
_camera_project = _fn("spume_camera_project", _u32, _P(CameraDesc), _pf, _pf)
_camera_unproject = _fn("spume_camera_unproject", _u32, _P(CameraDesc), _pf, _pf)
_step = _fn("spume_sim_step", _u32, _sim_p, _flt)
_get_foam_buffer = _fn("spume_sim_get_foam_buffer", _u32, _sim_p, _P(FoamBuffer))
_get_baseline_foam_buffer = _fn("spume_sim_get_baseline_foam_buffer", _u32, _sim_p,
                                _P(FoamBuffer))
_copy_foam = _fn("spume_sim_copy_foam", _u32, _sim_p, _P(FoamParticle), _sz, _P(_sz))
_get_screen_map = _fn("spume_sim_get_screen_map", _u32, _sim_p, _u32, _pf, _sz, _P(ScreenMap))
_get_water_buffer = _fn("spume_sim_get_water_buffer", _u32, _sim_p, _P(WaterBuffer))
_get_stats = _fn("spume_sim_get_stats", _u32, _sim_p, _P(Stats))
_water_input_init = _fn("spume_water_input_init", _u32, _P(WaterInput), _u32, _sz)
_set_water_particles = _fn("spume_sim_set_water_particles", _u32, _sim_p, _P(WaterInput))

if _abi_version() != ABI_VERSION:
    raise ImportError("spume: %s has ABI version %d, these bindings are for %d"
                      % (LIBRARY_PATH, _abi_version(), ABI_VERSION))

# ---------------------------------------------------------------------------------------------
# Errors


def version():
    """The library version string, e.g. '0.1.0'."""
    return _version_string().decode()


def abi_version():
    """The library's ABI version."""
    return int(_abi_version())


def status_name(status):
    """The name of a status code, e.g. 'SPUME_ERR_NOT_FOUND'."""
    return _status_name(status).decode()


def _message(handle):
    n = _last_error(handle, None, 0)
    if n <= 1:
        return ""
    buf = ctypes.create_string_buffer(n)
    _last_error(handle, buf, n)
    return buf.value.decode("utf-8", "replace")


class SpumeError(Exception):
    """A failed call: .status (int), .status_name and .message from spume_last_error."""

    def __init__(self, status, message):
        self.status = int(status)
        self.status_name = status_name(self.status)
        self.message = message
        super().__init__("%s: %s" % (self.status_name, message))


class StaleViewError(RuntimeError):
    """A borrowed view was used after a call that changed its simulation."""


def _check(status, handle=None):
    if status != OK:
        raise SpumeError(status, _message(handle))


# ---------------------------------------------------------------------------------------------
# Argument conversion

_NAMED = {
    "shape": {"box": EMITTER_SHAPE_BOX, "sphere": EMITTER_SHAPE_SPHERE,
              "cylinder": EMITTER_SHAPE_CYLINDER},
    "kind": {"vortex": FORCE_FIELD_VORTEX, "attractor": FORCE_FIELD_ATTRACTOR},
    "transfer": {"flip_pic": TRANSFER_FLIP_PIC, "apic": TRANSFER_APIC},
    "water_source": {"simulated": WATER_SOURCE_SIMULATED, "host": WATER_SOURCE_HOST},
    "pressure_preconditioner": {"multigrid": PRESSURE_PRECONDITIONER_MULTIGRID,
                                "mic0": PRESSURE_PRECONDITIONER_MIC0},
}


def _real(v, what):
    if isinstance(v, (str, bytes)) or not isinstance(v, numbers.Real):
        raise TypeError("%s must be a number, got %r" % (what, v))
    return float(v)


def _vec(v, n, what):
    if isinstance(v, (str, bytes, numbers.Real)):
        raise TypeError("%s must be a sequence of %d numbers, got %r" % (what, n, v))
    try:
        items = list(v)
    except TypeError:
        raise TypeError("%s must be a sequence of %d numbers, got %r" % (what, n, v)) from None
    if len(items) != n:
        raise ValueError("%s must have %d numbers, got %d" % (what, n, len(items)))
    return (ctypes.c_float * n)(*[_real(x, what) for x in items])


def _vec3(v, what):
    return _vec(v, 3, what)


def _matrix(m, layout, what):
    """(16 floats, layout) from 16 flat numbers (DEFAULT) or 4x4 rows m[r][c] (TRANSPOSED)."""
    # 4x4 rows have the translation in column 3 (math convention, numpy C order): flattened row
    # by row that is SPUME_MATRIX_LAYOUT_TRANSPOSED. An explicit layout wins.
    if _np is not None and isinstance(m, _np.ndarray):
        rows = m.shape == (4, 4)
        flat = m.reshape(-1).tolist()
    else:
        items = list(m)
        rows = len(items) == 4 and all(not isinstance(r, numbers.Real) for r in items)
        flat = [x for r in items for x in r] if rows else items
    if layout is None:
        layout = MATRIX_LAYOUT_TRANSPOSED if rows else MATRIX_LAYOUT_DEFAULT
    return _vec(flat, 16, what), _uint(layout, 32, "matrix_layout")


def _uint(v, bits, what):
    if isinstance(v, float):
        raise TypeError("%s must be an integer, got %r" % (what, v))
    try:
        i = operator.index(v)
    except TypeError:
        raise TypeError("%s must be an integer, got %r" % (what, v))
    if not 0 <= i < (1 << bits):
        raise ValueError("%s must be in [0, 2^%d), got %d" % (what, bits, i))
    return i


def _fill(struct, fields, what, forbidden=("struct_size", "abi_version")):
    """Sets struct fields from keyword overrides, converting and checking each value."""
    types = dict(struct._fields_)
    matrix_fields = {"transform"}
    for name, value in fields.items():
        if name in forbidden or name not in types:
            known = ", ".join(n for n in types if n not in forbidden)
            hint = " (set by the library)" if name in forbidden else ""
            raise TypeError("%s got an unexpected keyword argument %r%s; known: %s"
                            % (what, name, hint, known))
        t = types[name]
        if name in matrix_fields:
            m, layout = _matrix(value, fields.get("matrix_layout"), "%s.%s" % (what, name))
            setattr(struct, name, m)
            struct.matrix_layout = layout
        elif name == "matrix_layout" and "transform" in fields:
            continue  # applied with the transform
        elif issubclass(t, ctypes.Array):
            setattr(struct, name, _vec(value, t._length_, "%s.%s" % (what, name)))
        elif t is ctypes.c_float:
            setattr(struct, name, _real(value, "%s.%s" % (what, name)))
        elif t in (ctypes.c_uint32, ctypes.c_uint64):
            if isinstance(value, str) and name in _NAMED:
                try:
                    value = _NAMED[name][value.lower()]
                except KeyError:
                    raise ValueError("%s.%s must be one of %s, got %r"
                                     % (what, name, sorted(_NAMED[name]), value))
            bits = 8 * ctypes.sizeof(t)
            setattr(struct, name, _uint(value, bits, "%s.%s" % (what, name)))
        else:  # pragma: no cover - every settable field is one of the above
            raise TypeError("%s.%s cannot be set from Python" % (what, name))
    return struct


def _tuple3(a):
    return (a[0], a[1], a[2])


def _host_array(a, width, what):
    """(owner, pointer, count): one array of the host's water for spume_sim_set_water_particles.

    width 3: N triples as (N, 3) float32 (positions, velocities, forces); width 1: N ids as (N,)
    uint64. A numpy array that already is that dtype, C-contiguous and aligned is passed as it is:
    the pointer is its own memory, nothing is copied. Another numpy array is converted once with
    np.ascontiguousarray. Anything else is a sequence (of triples, for width 3), copied into a
    ctypes array. `owner` holds the memory: keep it until the call returns (the library copies the
    data in during the call and keeps no pointer).
    """
    ctype, npdtype = (ctypes.c_float, "float32") if width == 3 else (ctypes.c_uint64, "uint64")
    if _np is not None and isinstance(a, _np.ndarray):
        if width == 3 and (a.ndim != 2 or a.shape[1] != 3):
            raise ValueError("%s must be an (N, 3) array, got shape %s" % (what, a.shape))
        if width == 1 and a.ndim != 1:
            raise ValueError("%s must be an (N,) array, got shape %s" % (what, a.shape))
        if width == 3 and a.dtype.kind not in "fiu":
            raise TypeError("%s must hold numbers, got dtype %s" % (what, a.dtype))
        if width == 1:
            if a.dtype.kind not in "iu":
                raise TypeError("%s must hold integers, got dtype %s" % (what, a.dtype))
            if a.dtype.kind == "i" and a.size and int(a.min()) < 0:
                raise ValueError("%s must be >= 0, got %d" % (what, int(a.min())))
        if not (a.dtype == _np.dtype(npdtype) and a.flags.c_contiguous and a.flags.aligned):
            a = _np.ascontiguousarray(a, dtype=npdtype)
            if not a.flags.aligned:  # pragma: no cover - a view of an odd buffer
                a = a.copy()
        return a, a.ctypes.data_as(ctypes.POINTER(ctype)), int(a.shape[0])
    if isinstance(a, (str, bytes)):
        raise TypeError("%s must be a sequence, got %r" % (what, a))
    try:
        items = list(a)
    except TypeError:
        raise TypeError("%s must be a sequence%s, got %r"
                        % (what, " of (x, y, z) triples" if width == 3 else "", a)) from None
    if width == 3:
        flat = []
        for i, p in enumerate(items):
            if isinstance(p, (str, bytes)):
                raise TypeError("%s[%d] must be a triple (x, y, z) of numbers, got %r"
                                % (what, i, p))
            try:
                x, y, z = p
            except (TypeError, ValueError):
                raise ValueError("%s[%d] must be a triple (x, y, z), got %r"
                                 % (what, i, p)) from None
            flat += (x, y, z)
        try:
            arr = (ctypes.c_float * len(flat))(*flat)
        except TypeError:
            bad = next(v for v in flat if isinstance(v, (str, bytes)) or
                       not isinstance(v, numbers.Real))
            raise TypeError("%s must hold numbers, got %r" % (what, bad)) from None
        return arr, ctypes.cast(arr, ctypes.POINTER(ctype)), len(items)
    for i, v in enumerate(items):
        if isinstance(v, bool) or not isinstance(v, numbers.Integral):
            raise TypeError("%s[%d] must be an integer, got %r" % (what, i, v))
        if not 0 <= v < (1 << 64):
            raise ValueError("%s[%d] must be in [0, 2^64), got %d" % (what, i, v))
    arr = (ctypes.c_uint64 * len(items))(*items)
    return arr, ctypes.cast(arr, ctypes.POINTER(ctype)), len(items)


# ---------------------------------------------------------------------------------------------
# Camera


class Camera:
    """A camera (SpumeCameraDesc): Camera(**fields) overrides SPUME_CAMERA_DESC_INIT defaults."""

    def __init__(self, **fields):
        """Defaults (OpenGL, origin, looking down -z, 60 degrees, 800 x 600), then overrides."""
        self.desc = CameraDesc()
        _check(_camera_desc_init(ctypes.byref(self.desc), ABI_VERSION, ctypes.sizeof(CameraDesc)))
        _fill(self.desc, {k: v for k, v in fields.items() if k not in ("view", "projection")},
              "Camera")
        layouts = set()
        for name in ("view", "projection"):
            if name in fields:
                m, layout = _matrix(fields[name], fields.get("matrix_layout"), "Camera." + name)
                setattr(self.desc, name, m)
                layouts.add(layout)
        if len(layouts) > 1:
            raise ValueError("Camera: view and projection must share one layout (pass both as "
                             "4x4 rows or both flat, or give matrix_layout)")
        if layouts:
            self.desc.matrix_layout = layouts.pop()

    @classmethod
    def look_at(cls, eye, target, up=(0.0, 1.0, 0.0), fov_y=math.radians(60.0), near=0.1,
                far=100.0, width=800, height=600):
        """A perspective camera at eye looking at target (fov_y in radians, near/far in m)."""
        cam = cls()
        _check(_camera_look_at(ctypes.byref(cam.desc), _vec3(eye, "eye"),
                               _vec3(target, "target"), _vec3(up, "up"), _real(fov_y, "fov_y"),
                               _real(near, "near"), _real(far, "far"),
                               _uint(width, 32, "width"), _uint(height, 32, "height")))
        return cam

    def project(self, world):
        """World point -> (pixel x, pixel y from the top, view distance); SpumeError if behind."""
        out = _f3()
        _check(_camera_project(ctypes.byref(self.desc), _vec3(world, "world"), out))
        return _tuple3(out)

    def unproject(self, screen):
        """(pixel x, pixel y from the top, view distance) -> world point."""
        out = _f3()
        _check(_camera_unproject(ctypes.byref(self.desc), _vec3(screen, "screen"), out))
        return _tuple3(out)

    @property
    def view(self):
        """The view matrix, 16 floats in desc.matrix_layout."""
        return tuple(self.desc.view)

    @property
    def projection(self):
        """The projection matrix, 16 floats in desc.matrix_layout."""
        return tuple(self.desc.projection)

    @property
    def viewport(self):
        """(width, height) in pixels."""
        return (self.desc.viewport_width, self.desc.viewport_height)

    def __repr__(self):
        return "Camera(viewport=%r, view=%r, projection=%r)" % (
            self.viewport, self.view, self.projection)


# ---------------------------------------------------------------------------------------------
# Views

FoamRecord = collections.namedtuple(
    "FoamRecord", "position velocity lifetime kind angular_speed id")
"""One foam particle of copy_foam() without numpy."""


def _use_numpy(use_numpy):
    if use_numpy is None:
        return _np is not None
    if use_numpy and _np is None:
        raise RuntimeError("use_numpy=True but numpy is not available")
    return bool(use_numpy)


def _array(ptr, count, width, ctype, npdtype, sim, numpy, copy):
    """One buffer: a numpy array (view or copy) or a list (of tuples when width > 1)."""
    if not ptr:
        if count:
            return None  # an optional array the library does not fill yet
        if numpy:
            return _np.empty((0, width) if width > 1 else (0,), dtype=npdtype)
        return []
    n = count * width
    carr = (ctype * n).from_address(ctypes.cast(ptr, ctypes.c_void_p).value)
    if numpy:
        carr._spume_owner = sim  # the Simulation outlives the array
        a = _np.frombuffer(carr, dtype=npdtype)
        if width > 1:
            a = a.reshape(count, width)
        if copy:
            return a.copy()
        a.flags.writeable = False
        return a
    flat = carr[:]
    if width == 1:
        return flat
    return list(zip(*(flat[i::width] for i in range(width))))


class _View:
    """Base of WaterView and FoamView."""

    _ARRAYS = ()

    def __init__(self, sim, buf, copy, numpy):
        self._sim = sim
        self._buf = buf
        self._token = sim._mutations
        self._numpy = numpy
        self._copy = copy
        self.count = int(buf.count)
        self.generation = int(buf.generation)
        self._cache = {}
        if copy:
            for name, _, _, _ in self._ARRAYS:
                self._cache[name] = self._build(name)

    @property
    def is_numpy(self):
        """True when the arrays are numpy arrays."""
        return self._numpy

    @property
    def fresh(self):
        """True while the borrowed data is still valid (or the view owns copies)."""
        return self._copy or (self._sim._handle is not None
                              and self._sim._mutations == self._token)

    def _build(self, name):
        for n, width, ctype, npdtype in self._ARRAYS:
            if n == name:
                return _array(getattr(self._buf, n), self.count, width, ctype, npdtype,
                              self._sim, self._numpy, self._copy)
        raise AttributeError(name)

    def _get(self, name):
        if not self.fresh:
            raise StaleViewError(
                "this %s was taken before a call that changed the simulation; take a new one "
                "(or pass copy=True)" % type(self).__name__)
        if name not in self._cache:
            self._cache[name] = self._build(name)
        return self._cache[name]

    def __len__(self):
        return self.count

    def __repr__(self):
        return "%s(count=%d, generation=%d, %s)" % (
            type(self).__name__, self.count, self.generation,
            "copy" if self._copy else ("view" if self.fresh else "stale"))


class WaterView(_View):
    """Water particles: positions, velocities, angular_velocities (or None), ids, generation."""

    _ARRAYS = (
        ("positions", 3, ctypes.c_float, "float32"),
        ("velocities", 3, ctypes.c_float, "float32"),
        ("angular_velocities", 3, ctypes.c_float, "float32"),
        ("ids", 1, ctypes.c_uint64, "uint64"),
    )

    positions = property(lambda self: self._get("positions"),
                         doc="Positions (m): (N, 3) float32 array or list of (x, y, z).")
    velocities = property(lambda self: self._get("velocities"),
                          doc="Velocities (m/s): (N, 3) float32 array or list of tuples.")
    angular_velocities = property(lambda self: self._get("angular_velocities"),
                                  doc="Angular velocities (rad/s), or None until that stage is in.")
    ids = property(lambda self: self._get("ids"),
                   doc="Stable ids: (N,) uint64 array or list of ints.")


class FoamView(_View):
    """Foam particles: positions, velocities, lifetimes, kinds, angular_speeds, ids, generation."""

    _ARRAYS = (
        ("positions", 3, ctypes.c_float, "float32"),
        ("velocities", 3, ctypes.c_float, "float32"),
        ("lifetimes", 1, ctypes.c_float, "float32"),
        ("kinds", 1, ctypes.c_uint32, "uint32"),
        ("angular_speeds", 1, ctypes.c_float, "float32"),
        ("ids", 1, ctypes.c_uint64, "uint64"),
    )

    positions = property(lambda self: self._get("positions"),
                         doc="Positions (m): (N, 3) float32 array or list of (x, y, z).")
    velocities = property(lambda self: self._get("velocities"),
                          doc="Velocities (m/s): (N, 3) float32 array or list of tuples.")
    lifetimes = property(lambda self: self._get("lifetimes"), doc="Remaining lifespans (s).")
    kinds = property(lambda self: self._get("kinds"), doc="FOAM_KIND_* per particle.")
    angular_speeds = property(lambda self: self._get("angular_speeds"),
                              doc="|omega| of the water around each particle (rad/s).")
    ids = property(lambda self: self._get("ids"), doc="Stable ids.")


# ---------------------------------------------------------------------------------------------
# Simulation


class Simulation:
    """A simulation: Simulation(**desc_fields) overrides the SimDesc defaults; log=callable."""

    def __init__(self, *, log=None, **desc_fields):
        """Creates it (SpumeError on bad values; TypeError on unknown keywords)."""
        self._handle = None
        self._mutations = 0
        self._log = None
        # ctypes drops the GIL during calls; the C API wants one thread per handle at a time.
        # Reentrant, so a log callback may call back into the simulation.
        self._lock = threading.RLock()
        desc = SimDesc()
        _check(_sim_desc_init(ctypes.byref(desc), ABI_VERSION, ctypes.sizeof(SimDesc)))
        _fill(desc, desc_fields, "Simulation()",
              forbidden=("struct_size", "abi_version", "log_callback", "log_user_data"))
        if log is not None:
            if not callable(log):
                raise TypeError("log must be callable(level, message), got %r" % (log,))

            def trampoline(_user, level, message, _log=log):
                try:
                    _log(int(level), message.decode("utf-8", "replace") if message else "")
                except BaseException:  # never unwind into the library
                    traceback.print_exc()

            self._log = LogFn(trampoline)  # kept alive as long as the simulation
            desc.log_callback = self._log
        self.desc = desc
        handle = ctypes.c_void_p()
        _check(_sim_create(ctypes.byref(desc), ctypes.byref(handle)))
        self._handle = handle

    @classmethod
    def from_scene_file(cls, path, size=None):
        """Creates a simulation from a scene file (TOML); size names a [size.NAME] table or is None.
        SpumeError's message names the file, line and field."""
        self = cls.__new__(cls)
        self._handle = None
        self._mutations = 0
        self._log = None
        self._lock = threading.RLock()
        self.desc = None
        handle = ctypes.c_void_p()
        _check(_sim_create_from_scene_file(
            os.fsencode(path), None if size is None else size.encode("utf-8"),
            ctypes.byref(handle)))
        self._handle = handle
        return self

    @classmethod
    def load(cls, path):
        """Creates a simulation from a checkpoint written by save(); stepping it gives bit for bit
        what the saved one would have. SpumeError (IO, INVALID_ARGUMENT) names what is wrong with
        the file: missing, not a checkpoint, truncated, corrupted, a newer format."""
        self = cls.__new__(cls)
        self._handle = None
        self._mutations = 0
        self._log = None
        self._lock = threading.RLock()
        self.desc = None
        handle = ctypes.c_void_p()
        _check(_sim_load(os.fsencode(path), ctypes.byref(handle)))
        self._handle = handle
        return self

    def save(self, path):
        """Writes the whole state to a checkpoint file (through path.tmp and a rename)."""
        self._call(_sim_save, os.fsencode(path))

    # -- lifetime

    def close(self):
        """Destroys the simulation (joins its threads); later calls raise ValueError."""
        lock = getattr(self, "_lock", None)
        if lock is None:  # __init__ failed before the lock existed
            return
        with lock:
            if self._handle is not None:
                h, self._handle = self._handle, None
                self._mutations += 1
                _sim_destroy(h)

    @property
    def closed(self):
        """True after close()."""
        return self._handle is None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass

    def __repr__(self):
        return "<spume.Simulation %s>" % ("closed" if self._handle is None else "open")

    def _h(self):
        if self._handle is None:
            raise ValueError("operation on a closed spume.Simulation")
        return self._handle

    def _call(self, fn, *args):
        with self._lock:
            h = self._h()
            _check(fn(h, *args), h)

    def _mut(self, fn, *args):
        with self._lock:
            h = self._h()
            self._mutations += 1  # borrowed views die with any mutating call
            _check(fn(h, *args), h)

    def last_error(self):
        """The message of this simulation's last failed call."""
        with self._lock:
            return _message(self._h())

    # -- scene

    def add_fluid_box(self, box_min, box_max, velocity=(0.0, 0.0, 0.0)):
        """Fills a box (clipped to the domain, minus solids) with water moving at velocity."""
        self._mut(_add_fluid_box, _vec3(box_min, "box_min"), _vec3(box_max, "box_max"),
                  _vec3(velocity, "velocity"))

    def add_solid_box(self, box_min, box_max):
        """Adds a solid box in its local frame; returns its id."""
        out = _u32()
        self._mut(_add_solid_box, _vec3(box_min, "box_min"), _vec3(box_max, "box_max"),
                  ctypes.byref(out))
        return out.value

    def add_solid_sphere(self, center, radius):
        """Adds a solid sphere in its local frame; returns its id."""
        out = _u32()
        self._mut(_add_solid_sphere, _vec3(center, "center"), _real(radius, "radius"),
                  ctypes.byref(out))
        return out.value

    def add_solid_mesh(self, positions, indices):
        """Adds a closed triangle mesh (vertices as triples, indices flat or as triples)."""
        if _np is not None and isinstance(positions, _np.ndarray):
            pos = [float(x) for x in positions.reshape(-1).tolist()]
        else:
            pos = [_real(x, "positions") for p in positions for x in
                   (p if not isinstance(p, numbers.Real) else (p,))]
        if _np is not None and isinstance(indices, _np.ndarray):
            idx = indices.reshape(-1).tolist()
        else:
            idx = [x for t in indices for x in (t if not isinstance(t, numbers.Integral) else (t,))]
        if len(pos) % 3:
            raise ValueError("positions must hold 3 numbers per vertex, got %d numbers" % len(pos))
        idx = [_uint(i, 32, "indices") for i in idx]
        out = _u32()
        self._mut(_add_solid_mesh, (ctypes.c_float * len(pos))(*pos), len(pos) // 3,
                  (ctypes.c_uint32 * len(idx))(*idx), len(idx), ctypes.byref(out))
        return out.value

    def set_solid_transform(self, solid_id, world_from_local, layout=None):
        """Sets where a solid is at the end of the next step (rigid; 16 floats or 4x4 rows)."""
        m, layout = _matrix(world_from_local, layout, "world_from_local")
        self._mut(_set_solid_transform, _uint(solid_id, 32, "solid_id"), m, layout)

    def remove_solid(self, solid_id):
        """Removes a solid."""
        self._mut(_remove_solid, _uint(solid_id, 32, "solid_id"))

    def add_emitter(self, **fields):
        """Adds an emitter from EmitterDesc keyword overrides (shape='box'|'sphere'|...); its id."""
        desc = EmitterDesc()
        _check(_emitter_desc_init(ctypes.byref(desc), ABI_VERSION, ctypes.sizeof(EmitterDesc)))
        _fill(desc, fields, "add_emitter()")
        out = _u32()
        self._mut(_add_emitter, ctypes.byref(desc), ctypes.byref(out))
        return out.value

    def set_emitter_transform(self, emitter_id, world_from_local, layout=None):
        """Sets where an emitter is at the end of the next step (rigid)."""
        m, layout = _matrix(world_from_local, layout, "world_from_local")
        self._mut(_set_emitter_transform, _uint(emitter_id, 32, "emitter_id"), m, layout)

    def set_emitter_enabled(self, emitter_id, enabled):
        """Turns an emitter on or off."""
        self._mut(_set_emitter_enabled, _uint(emitter_id, 32, "emitter_id"), 1 if enabled else 0)

    def remove_emitter(self, emitter_id):
        """Removes an emitter."""
        self._mut(_remove_emitter, _uint(emitter_id, 32, "emitter_id"))

    def add_kill_box(self, box_min, box_max):
        """Adds a world-space box where water is removed; returns its id."""
        out = _u32()
        self._mut(_add_kill_box, _vec3(box_min, "box_min"), _vec3(box_max, "box_max"),
                  ctypes.byref(out))
        return out.value

    def remove_kill_region(self, region_id):
        """Removes a kill region."""
        self._mut(_remove_kill_region, _uint(region_id, 32, "region_id"))

    @staticmethod
    def _force_desc(fields, what):
        desc = ForceFieldDesc()
        _check(_force_field_desc_init(ctypes.byref(desc), ABI_VERSION,
                                      ctypes.sizeof(ForceFieldDesc)))
        return _fill(desc, fields, what)

    def add_force_field(self, **fields):
        """Adds a force field from ForceFieldDesc overrides (kind='vortex'|'attractor'); its id."""
        desc = self._force_desc(fields, "add_force_field()")
        out = _u32()
        self._mut(_add_force_field, ctypes.byref(desc), ctypes.byref(out))
        return out.value

    def set_force_field(self, field_id, **fields):
        """Replaces a force field with ForceFieldDesc defaults plus these overrides."""
        desc = self._force_desc(fields, "set_force_field()")
        self._mut(_set_force_field, _uint(field_id, 32, "field_id"), ctypes.byref(desc))

    def remove_force_field(self, field_id):
        """Removes a force field."""
        self._mut(_remove_force_field, _uint(field_id, 32, "field_id"))

    def set_gravity(self, gravity):
        """Sets gravity (m/s^2)."""
        self._mut(_set_gravity, _vec3(gravity, "gravity"))

    def set_water_particles(self, positions, velocities, ids=None, forces=None,
                            particle_radius=0.0):
        """Hands the host's water for the next step to a water_source="host" simulation.

        positions and velocities (m, m/s): N triples each, as (N, 3) arrays or sequences of
        (x, y, z); ids (optional): N stable uint64 ids, the same particle keeping its id from frame
        to frame (angular momentum rides with them); forces (optional): N non-gravitational
        accelerations (m/s^2), else derived from the change of each id's velocity;
        particle_radius: 0 = from cell_size. numpy float32 (uint64 for ids) C-contiguous arrays
        are passed without a copy; other arrays are converted once. The library copies the data
        during the call, so the arrays may be reused at once. ValueError for mismatched lengths
        or shapes (before the library is called); SpumeError (nothing changed) for a NaN or
        out-of-domain particle (the message names its index), a repeated id, more than
        max_water_particles (ERR_CAPACITY_EXCEEDED), or a simulation with its own water.
        """
        pos = _host_array(positions, 3, "positions")
        vel = _host_array(velocities, 3, "velocities")
        idv = None if ids is None else _host_array(ids, 1, "ids")
        frc = None if forces is None else _host_array(forces, 3, "forces")
        n = pos[2]
        for name, arr in (("velocities", vel), ("ids", idv), ("forces", frc)):
            if arr is not None and arr[2] != n:
                raise ValueError("%d %s for %d positions: give one per particle"
                                 % (arr[2], name, n))
        inp = WaterInput()
        _check(_water_input_init(ctypes.byref(inp), ABI_VERSION, ctypes.sizeof(WaterInput)))
        inp.count = n
        inp.positions = pos[1]
        inp.velocities = vel[1]
        if idv is not None:
            inp.ids = idv[1]
        if frc is not None:
            inp.forces = frc[1]
        inp.particle_radius = _real(particle_radius, "particle_radius")
        self._mut(_set_water_particles, ctypes.byref(inp))
        # pos, vel, idv and frc own the memory inp points into; they live until here, past the
        # call, which copied the data in.

    def set_camera(self, camera):
        """Sets the camera the foam is found from (spume_sim_set_projection_matrix)."""
        if not isinstance(camera, Camera):
            raise TypeError("set_camera takes a spume.Camera, got %r" % (camera,))
        self._mut(_set_projection_matrix, ctypes.byref(camera.desc))

    # -- step and read back

    def step(self, dt):
        """Advances by dt seconds (finite, > 0, <= max_dt)."""
        self._mut(_step, _real(dt, "dt"))

    def stats(self):
        """Statistics of the last step (a Stats struct; .as_dict() for a dict)."""
        s = Stats()
        s.struct_size = ctypes.sizeof(Stats)
        self._call(_get_stats, ctypes.byref(s))
        return s

    def water(self, copy=False, use_numpy=None):
        """Water particles: numpy views (copy=False) or copies, or lists without numpy."""
        buf = WaterBuffer()
        with self._lock:
            self._call(_get_water_buffer, ctypes.byref(buf))
            return WaterView(self, buf, copy, _use_numpy(use_numpy))

    def foam(self, copy=False, use_numpy=None):
        """Foam particles: numpy views (copy=False) or copies, or lists without numpy."""
        buf = FoamBuffer()
        with self._lock:
            self._call(_get_foam_buffer, ctypes.byref(buf))
            return FoamView(self, buf, copy, _use_numpy(use_numpy))

    def baseline_foam(self, copy=False, use_numpy=None):
        """Comparison mode (compare_baseline=1): the foam advected without the angular term, as
        foam() (numpy views or copies, or lists); SpumeError ERR_NOT_FOUND when the mode is off."""
        buf = FoamBuffer()
        with self._lock:
            self._call(_get_baseline_foam_buffer, ctypes.byref(buf))
            return FoamView(self, buf, copy, _use_numpy(use_numpy))

    def screen_map(self, kind=SCREEN_MAP_DEPTH, use_numpy=None):
        """(ScreenMap, data): a (height, width) float32 array (a copy) or a list of rows.

        A copy because the C API has no borrowed map (spume_sim_get_screen_map copies into the
        caller's buffer): the library writes straight into the array's memory, once."""
        # kind: a SCREEN_MAP_* value or "depth", "acceleration", "curvature", "candidates".
        if isinstance(kind, str):
            try:
                kind = {"depth": SCREEN_MAP_DEPTH, "acceleration": SCREEN_MAP_ACCELERATION,
                        "curvature": SCREEN_MAP_CURVATURE,
                        "candidates": SCREEN_MAP_CANDIDATES}[kind.lower()]
            except KeyError:
                raise ValueError("unknown screen map kind %r" % kind) from None
        kind = _uint(kind, 32, "kind")
        info = ScreenMap()
        data = (ctypes.c_float * 0)()
        cap = 0
        with self._lock:
            h = self._h()
            while True:
                st = _get_screen_map(h, kind, data, cap, ctypes.byref(info))
                need = info.width * info.height
                if st == ERR_BUFFER_TOO_SMALL and need > cap:
                    cap = need
                    data = (ctypes.c_float * cap)()
                    continue
                _check(st, h)
                break
        if _use_numpy(use_numpy):
            if need == 0:
                return info, _np.empty((info.height, info.width), dtype=_np.float32)
            return info, _np.frombuffer(data, dtype=_np.float32, count=need).reshape(
                info.height, info.width)
        flat = data[:need]
        return info, [flat[r * info.width:(r + 1) * info.width] for r in range(info.height)]

    def copy_foam(self, use_numpy=None):
        """A copy of the foam: numpy structured array (FoamParticle dtype) or list of FoamRecord."""
        need = _sz(0)
        cap = 0
        arr = (FoamParticle * 0)()
        with self._lock:
            h = self._h()
            while True:
                st = _copy_foam(h, arr, cap, ctypes.byref(need))
                if st == ERR_BUFFER_TOO_SMALL and need.value > cap:
                    cap = need.value
                    arr = (FoamParticle * cap)()
                    continue
                _check(st, h)
                break
        n = need.value
        if _use_numpy(use_numpy):
            return _np.frombuffer(arr, dtype=_np.dtype(FoamParticle), count=n) if n else \
                _np.empty(0, dtype=_np.dtype(FoamParticle))
        return [FoamRecord(_tuple3(p.position), _tuple3(p.velocity), p.lifetime, p.kind,
                           p.angular_speed, p.id) for p in arr[:n]]
