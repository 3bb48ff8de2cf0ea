"""Tests of the Python bindings: run with plain `python3 bindings/python/tests/test_spume.py`."""

# Needs `pip install ./bindings/python`, or SPUME_LIBRARY=/path/to/libspume.so and
# PYTHONPATH=bindings/python. Also runs under pytest (`pytest bindings/python/tests`). Optional: SPUME_INCLUDE_DIR (default: include/ of this checkout),
# SPUME_TEST_TMPDIR (where the C size program is built; default: a temporary directory),
# SPUME_NO_NUMPY=1 (test the list path only, even when numpy is installed).

import ctypes
import math
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

HERE = os.path.dirname(os.path.abspath(__file__))

# No sys.path entry for the source tree here: `spume` is whichever the environment gives (the
# installed package, or bindings/python on PYTHONPATH), so an installed package is what its tests
# test. SPUME_TEST_INSTALLED=1 (CI's fresh virtualenv) also checks that it is the installed one.
import spume  # noqa: E402

INCLUDE_DIR = os.environ.get("SPUME_INCLUDE_DIR") or os.path.normpath(
    os.path.join(HERE, "..", "..", "..", "include"))
DT = 1.0 / 60.0
NP = None
if spume.HAVE_NUMPY:
    import numpy as NP  # noqa: E402


def small_sim(**kw):
    """The test scene's simulation: a 0.5 m domain with 1/32 m cells."""
    args = dict(domain_min=(0, 0, 0), domain_max=(0.5, 0.5, 0.5), cell_size=1.0 / 32.0,
                worker_count=2, seed=7)
    args.update(kw)
    return spume.Simulation(**args)


def FoamBufferOf(sim, fn):
    """The raw SpumeFoamBuffer that fn (a spume_sim_get_*foam_buffer) fills, for comparisons."""
    buf = spume.FoamBuffer()
    sim._call(fn, ctypes.byref(buf))
    return buf


class Errors(unittest.TestCase):
    """SpumeError checks shared by the tests."""

    def assertSpumeError(self, status, fn, *args, **kw):
        with self.assertRaises(spume.SpumeError) as cm:
            fn(*args, **kw)
        e = cm.exception
        self.assertEqual(e.status, status, "%s: wanted %s" % (e, spume.status_name(status)))
        self.assertEqual(e.status_name, spume.status_name(status))
        self.assertTrue(e.message, "empty message")
        self.assertIn(e.message, str(e))
        return e


class TestLibrary(unittest.TestCase):
    def test_version_and_status_names(self):
        self.assertEqual(spume.abi_version(), spume.ABI_VERSION)
        self.assertTrue(spume.version())
        self.assertEqual(spume.status_name(spume.ERR_NOT_FOUND), "SPUME_ERR_NOT_FOUND")
        self.assertEqual(spume.status_name(12345), "SPUME_STATUS_UNKNOWN")
        self.assertTrue(os.path.isfile(spume.LIBRARY_PATH))

    def test_installed_package(self):
        # CI's fresh virtualenv sets SPUME_TEST_INSTALLED=1: the package and its library must be
        # the installed ones (site-packages), not the source tree or a build folder.
        if os.environ.get("SPUME_TEST_INSTALLED", "") in ("", "0"):
            self.skipTest("SPUME_TEST_INSTALLED not set (testing spume from %s)"
                          % os.path.dirname(spume.__file__))
        import sysconfig
        pkg = os.path.dirname(os.path.realpath(spume.__file__))
        site = os.path.realpath(sysconfig.get_paths()["platlib"])
        self.assertEqual(os.path.dirname(pkg), site, "spume imported from outside site-packages")
        self.assertFalse(os.environ.get("SPUME_LIBRARY"), "SPUME_LIBRARY overrides the wheel's")
        self.assertEqual(os.path.realpath(spume.LIBRARY_PATH), os.path.join(pkg, "libspume.so"))
        self.assertTrue(spume.HAVE_NUMPY, "numpy is a dependency of the package")

    def test_header_layout_matches_ctypes(self):
        # The import-time check, once more, visibly.
        for cname, cls in spume.STRUCTS.items():
            size, fields = spume.header_layout(cname)
            self.assertEqual(ctypes.sizeof(cls), size, cname)
            self.assertEqual([(n, getattr(cls, n).offset) for n, _ in cls._fields_], fields)

    def test_struct_sizes_against_a_c_compiler(self):
        cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc") or \
            shutil.which("clang")
        if not cc:
            print("\nSKIP struct sizes against C: no C compiler (cc, gcc, clang) on PATH",
                  file=sys.stderr)
            self.skipTest("no C compiler (cc, gcc, clang) on PATH")
        self.assertTrue(os.path.isfile(os.path.join(INCLUDE_DIR, "spume.h")),
                        "spume.h not in %s (set SPUME_INCLUDE_DIR)" % INCLUDE_DIR)
        consts = sorted(k for k, v in vars(spume).items()
                        if k.isupper() and isinstance(v, int) and not isinstance(v, bool)
                        and k not in ("HAVE_NUMPY",))
        lines = ["#include <stdio.h>", "#include <stddef.h>", '#include "spume.h"',
                 "int main(void) {"]
        for cname, cls in spume.STRUCTS.items():
            lines.append('  printf("S %s %%zu\\n", sizeof(%s));' % (cname, cname))
            for field, _ in cls._fields_:
                lines.append('  printf("F %s.%s %%zu\\n", offsetof(%s, %s));'
                             % (cname, field, cname, field))
        for k in consts:
            lines.append('  printf("C %s %%lld\\n", (long long)SPUME_%s);' % (k, k))
        lines += ["  return 0;", "}", ""]
        base = os.environ.get("SPUME_TEST_TMPDIR")
        if base:
            os.makedirs(base, exist_ok=True)
        tmp = tempfile.mkdtemp(prefix="spume-sizes-", dir=base)
        try:
            src = os.path.join(tmp, "sizes.c")
            exe = os.path.join(tmp, "sizes")
            with open(src, "w") as f:
                f.write("\n".join(lines))
            r = subprocess.run([cc, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic",
                                "-I", INCLUDE_DIR, src, "-o", exe],
                               capture_output=True, text=True)
            self.assertEqual(r.returncode, 0, "%s failed:\n%s" % (cc, r.stderr))
            r = subprocess.run([exe], capture_output=True, text=True, check=True)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
        seen = 0
        for line in r.stdout.splitlines():
            kind, name, value = line.split()
            value = int(value)
            if kind == "S":
                self.assertEqual(ctypes.sizeof(spume.STRUCTS[name]), value, "sizeof " + name)
                self.assertEqual(spume.header_layout(name)[0], value, "computed sizeof " + name)
            elif kind == "F":
                s, field = name.split(".")
                self.assertEqual(getattr(spume.STRUCTS[s], field).offset, value,
                                 "offsetof " + name)
            else:
                self.assertEqual(getattr(spume, name), value, "SPUME_" + name)
            seen += 1
        self.assertGreater(seen, 100)


class TestDesc(Errors):
    def test_defaults_and_overrides(self):
        with small_sim(max_dt=0.05, transfer="apic", reseed=False) as sim:
            d = sim.desc
            self.assertEqual(tuple(d.domain_max), (0.5, 0.5, 0.5))
            self.assertAlmostEqual(d.cell_size, 1 / 32)
            self.assertAlmostEqual(d.max_dt, 0.05)
            self.assertEqual(d.transfer, spume.TRANSFER_APIC)
            self.assertEqual(d.reseed, 0)
            self.assertEqual(d.particles_per_cell, 8)  # a default kept
            self.assertEqual(d.struct_size, ctypes.sizeof(spume.SimDesc))

    def test_pressure_preconditioner(self):
        with small_sim() as sim:
            self.assertEqual(sim.desc.pressure_preconditioner,
                             spume.PRESSURE_PRECONDITIONER_MULTIGRID, "the default")
        with small_sim(pressure_preconditioner="mic0") as sim:
            self.assertEqual(sim.desc.pressure_preconditioner, spume.PRESSURE_PRECONDITIONER_MIC0)
            sim.add_fluid_box((0, 0, 0), (0.2, 0.2, 0.5), (0, 0, 0))
            sim.step(0.01)
        with self.assertRaises(ValueError):
            small_sim(pressure_preconditioner="jacobi")
        self.assertSpumeError(spume.ERR_INVALID_ARGUMENT, small_sim, pressure_preconditioner=7)

    def test_unknown_or_bad_keywords(self):
        with self.assertRaises(TypeError):
            spume.Simulation(not_a_field=1)
        with self.assertRaises(TypeError):
            spume.Simulation(struct_size=8)
        with self.assertRaises(TypeError):
            spume.Simulation(log_callback=None)
        with self.assertRaises(TypeError):
            spume.Simulation(cell_size="0.1")
        with self.assertRaises(TypeError):
            spume.Simulation(worker_count=1.5)
        with self.assertRaises(ValueError):
            spume.Simulation(worker_count=-1)
        with self.assertRaises(ValueError):
            spume.Simulation(domain_max=(1, 1))
        with self.assertRaises(TypeError):
            spume.Simulation(log="not callable")

    def test_bad_values_are_spume_errors(self):
        e = self.assertSpumeError(spume.ERR_INVALID_ARGUMENT, spume.Simulation, cell_size=-1.0)
        self.assertIn("cell_size", e.message)
        self.assertSpumeError(spume.ERR_INVALID_ARGUMENT, small_sim,
                              domain_min=(1, 1, 1), domain_max=(0, 0, 0))


class TestCamera(Errors):
    def test_look_at_project_unproject(self):
        centre = (0.25, 0.25, 0.25)
        cam = spume.Camera.look_at((0.25, 0.25, 1.5), centre, (0, 1, 0), 1.0, 0.1, 10.0,
                                   640, 480)
        self.assertEqual(cam.viewport, (640, 480))
        x, y, d = cam.project(centre)
        self.assertAlmostEqual(x, 320.0, delta=0.01)
        self.assertAlmostEqual(y, 240.0, delta=0.01)
        self.assertAlmostEqual(d, 1.25, delta=1e-4)
        corner = (0.5, 0.5, 0.5)
        for a, b in zip(cam.unproject(cam.project(corner)), corner):
            self.assertAlmostEqual(a, b, delta=1e-4)
        self.assertLess(cam.project((0.5, 0.4, 0.5))[1], y, "higher points nearer the top row")
        self.assertSpumeError(spume.ERR_INVALID_ARGUMENT, cam.project, (0.25, 0.25, 3.0))

    def test_defaults_and_fields(self):
        cam = spume.Camera()
        self.assertEqual(cam.viewport, (800, 600))
        x, y, d = cam.project((0, 0, -2))
        self.assertAlmostEqual(x, 400.0, delta=0.01)
        self.assertAlmostEqual(y, 300.0, delta=0.01)
        self.assertAlmostEqual(d, 2.0, delta=1e-5)
        with self.assertRaises(TypeError):
            spume.Camera(bogus=1)
        # A 4x4 given as rows is sent transposed; the same camera either way.
        v = cam.view
        rows = [[v[c * 4 + r] for c in range(4)] for r in range(4)]
        p = cam.projection
        prow = [[p[c * 4 + r] for c in range(4)] for r in range(4)]
        cam2 = spume.Camera(view=rows, projection=prow)
        self.assertEqual(cam2.desc.matrix_layout, spume.MATRIX_LAYOUT_TRANSPOSED)
        for a, b in zip(cam2.project((0.1, 0.2, -3)), cam.project((0.1, 0.2, -3))):
            self.assertAlmostEqual(a, b, delta=1e-3)
        bad = spume.Camera(clip_depth=7)
        with small_sim() as sim:
            self.assertSpumeError(spume.ERR_INVALID_ARGUMENT, sim.set_camera, bad)


class TestDamBreak(Errors):
    """The same scene and checks as bindings/cpp/test_spume.cpp."""

    def test_dam_break(self):
        log = []
        sim = small_sim(log=lambda level, msg: log.append((level, msg)))
        with sim:
            sim.add_fluid_box((0, 0, 0), (0.2, 0.3, 0.5))
            seeded = sim.water().count
            self.assertTrue(6000 < seeded < 9000, "dam break seeded %d" % seeded)

            sphere = sim.add_solid_sphere((0.35, 0.1, 0.25), 0.05)
            box = sim.add_solid_box((0.40, 0.0, 0.15), (0.44, 0.08, 0.35))
            # Where the box is at the end of the next step: a small move (0.3 m/s).
            sim.set_solid_transform(box, [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0.005, 1])
            verts = [(0.30, 0.30, 0.10), (0.40, 0.30, 0.10), (0.30, 0.40, 0.10),
                     (0.30, 0.30, 0.20)]
            tris = [(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]
            mesh = sim.add_solid_mesh(verts, tris)
            self.assertEqual(len({sphere, box, mesh}), 3)
            self.assertNotIn(0, (sphere, box, mesh))
            sim.remove_solid(mesh)

            def at(x, y, z):
                return [[1, 0, 0, x], [0, 1, 0, y], [0, 0, 1, z], [0, 0, 0, 1]]

            emitter = sim.add_emitter(shape="sphere", radius=0.03, velocity=(0, -0.5, 0),
                                      rate=0.002, transform=at(0.1, 0.4, 0.25))
            sim.set_emitter_transform(emitter, at(0.12, 0.4, 0.25))
            sim.set_emitter_enabled(emitter, False)
            sim.set_emitter_enabled(emitter, True)
            kill = sim.add_kill_box((0.45, 0.45, 0.45), (0.5, 0.5, 0.5))
            field = sim.add_force_field(kind="vortex", center=(0.25, 0, 0.25), axis=(0, 1, 0),
                                        radius=0.2, swirl=0.5, ramp_duration=0.1)
            sim.set_force_field(field, kind="attractor", center=(0.25, 0.25, 0.25),
                                strength=0.1, radius=0.1)
            sim.set_gravity((0, -9.81, 0))
            sim.set_camera(spume.Camera.look_at((0.25, 0.25, 1.5), (0.25, 0.25, 0.25),
                                                width=640, height=480))

            gen = sim.water().generation
            for i in range(20):
                sim.step(DT)
                w = sim.water()
                self.assertNotEqual(w.generation, gen, "generation changes at step %d" % i)
                gen = w.generation
            sim.remove_emitter(emitter)
            sim.remove_kill_region(kill)
            sim.remove_force_field(field)
            sim.remove_solid(sphere)

            st = sim.stats()
            w = sim.water()
            print("\nafter 20 steps: %d particles, t = %.4f s, %d substeps, %d PCG iterations, "
                  "max speed %.3f m/s" % (w.count, st.time, st.substeps,
                                          st.pressure_iterations, st.max_speed))
            self.assertEqual(st.struct_size, ctypes.sizeof(spume.Stats))
            self.assertEqual(st.step, 20)
            self.assertAlmostEqual(st.time, 20 * DT, delta=1e-4)
            self.assertEqual(st.water_count, w.count)
            self.assertTrue(seeded / 2 < w.count < 2 * seeded)
            self.assertGreaterEqual(st.substeps, 1)
            self.assertEqual(st.pressure_converged, 1)
            self.assertTrue(0.1 < st.max_speed < 10.0, "the column is falling")
            self.assertEqual(st.as_dict()["step"], 20)
            pos = w.positions
            self.assertEqual(len(pos), w.count)
            flat = [x for p in pos for x in p] if not w.is_numpy else pos.reshape(-1).tolist()
            self.assertTrue(all(math.isfinite(x) and -1e-4 <= x <= 0.5 + 1e-4 for x in flat),
                            "every particle inside the domain")
            self.assertEqual(len(w.ids), w.count)
            self.assertEqual(len(set(int(i) for i in w.ids)), w.count, "ids are unique")

            foam = sim.foam()
            self.assertEqual(foam.generation, w.generation)
            self.assertEqual(st.foam_count, foam.count)
            copied = sim.copy_foam()
            self.assertEqual(len(copied), foam.count)
            self.assertEqual([int(i) for i in copied["id"]] if foam.is_numpy else
                             [r.id for r in copied], [int(i) for i in foam.ids])
            print("foam: %d particles" % foam.count)

            info, depth = sim.screen_map("depth")
            self.assertGreater(info.width, 0)
            self.assertEqual(len(depth), info.height)
            self.assertEqual(len(depth[0]), info.width)
            flat = [float(x) for row in depth for x in row]
            seen = sum(1 for x in flat if math.isfinite(x))
            print("depth map: %d x %d nodes at %.1f px, %d see water"
                  % (info.width, info.height, info.spacing, seen))
            self.assertTrue(0 < seen < len(flat), "the depth map sees water and air")
            self.assertSpumeError(spume.ERR_INVALID_ARGUMENT, sim.screen_map, 99)
            with self.assertRaises(ValueError):
                sim.screen_map("nope")

            # Bad input: the right status, nothing changed, and the simulation keeps stepping.
            before = w.count
            self.assertSpumeError(spume.ERR_INVALID_ARGUMENT, sim.step, -1.0)
            self.assertSpumeError(spume.ERR_INVALID_ARGUMENT, sim.step, float("nan"))
            self.assertEqual(sim.stats().step, 20, "a rejected step does not step")
            self.assertSpumeError(spume.ERR_INVALID_ARGUMENT, sim.add_fluid_box,
                                  (0.3, 0.3, 0.3), (0.1, 0.1, 0.1))
            self.assertSpumeError(spume.ERR_INVALID_ARGUMENT, sim.add_solid_box,
                                  (0.3, 0.3, 0.3), (0.1, 0.1, 0.1))
            self.assertEqual(sim.water().count, before, "a rejected fluid box adds nothing")
            self.assertEqual(sim.water().generation, gen, "rejected calls leave the generation")
            self.assertSpumeError(spume.ERR_NOT_FOUND, sim.remove_solid, 9999)
            self.assertSpumeError(spume.ERR_NOT_FOUND, sim.set_solid_transform, 9999,
                                  at(0, 0, 0))
            self.assertSpumeError(spume.ERR_NOT_FOUND, sim.remove_emitter, emitter)
            scaled = at(0, 0, 0)
            scaled[0][0] = 2.0
            self.assertSpumeError(spume.ERR_INVALID_ARGUMENT, sim.set_solid_transform, box,
                                  scaled)
            self.assertSpumeError(spume.ERR_INVALID_ARGUMENT, sim.set_solid_transform, box,
                                  at(0, 0, 0), 7)
            self.assertIn("layout", sim.last_error())
            self.assertIn(spume.LOG_ERROR, [lvl for lvl, _ in log], "errors reach the log")

            sim.step(DT)
            self.assertEqual(sim.stats().step, 21, "the simulation steps after the errors")
            with small_sim() as other:
                self.assertSpumeError(spume.ERR_NOT_FOUND, other.screen_map)
            self.assertNotEqual(sim.water().generation, gen)
        self.assertTrue(sim.closed)


# ---- host-fed water ------------------------------------------------------------------------

TANK = (0.5, 0.1, 0.25)       # L x H (still depth) x W (m)
LATTICE = (24, 5, 12)         # 1440 particles, about 2 per 1/24 m cell along each axis
N_HOST = LATTICE[0] * LATTICE[1] * LATTICE[2]


def host_sim(**kw):
    """A host-water simulation over TANK with a camera on the water."""
    args = dict(domain_max=(TANK[0], 2 * TANK[1], TANK[2]), cell_size=1.0 / 24.0,
                worker_count=2, water_source="host", max_water_particles=N_HOST)
    args.update(kw)
    sim = spume.Simulation(**args)
    sim.set_camera(spume.Camera.look_at((0.25, 0.35, 0.75), (0.25, 0.05, 0.125), fov_y=1.0,
                                        near=0.05, far=10.0, width=320, height=240))
    return sim


def wave_lists(t, drift=0.5, amplitude=0.035):
    """Eq. 17's wave on the lattice at time t, as lists of (x, y, z) (no numpy)."""
    nx, ny, nz = LATTICE
    length, depth, width = TANK
    tau = 2.0 * math.pi
    k, om = tau / 0.25, tau * 1.5
    pos, vel = [], []
    for iz in range(nz):
        for iy in range(ny):
            for ix in range(nx):
                x0, s, z0 = (ix + 0.5) / nx * length, (iy + 0.5) / ny, (iz + 0.5) / nz * width
                x = math.fmod(x0 + drift * t, length)
                ph = k * x + math.sin(tau * z0 / width)
                eta = amplitude * math.sin(ph) * math.cos(om * t)
                deta = amplitude * (k * drift * math.cos(ph) * math.cos(om * t) -
                                    om * math.sin(ph) * math.sin(om * t))
                pos.append((x, s * (depth + eta), z0))
                vel.append((drift, s * deta, 0.0))
    return pos, vel


def wave_frame(t, drift=0.5, amplitude=0.035):
    """The wave as the host would hold it: float32 (N, 3) arrays with numpy, lists without."""
    pos, vel = wave_lists(t, drift, amplitude)
    if NP is None:
        return pos, vel
    return NP.array(pos, dtype=NP.float32), NP.array(vel, dtype=NP.float32)


def host_ids():
    ids = [7000 + 2 * i for i in range(N_HOST)]  # any unique ids, stable across frames
    return NP.array(ids, dtype=NP.uint64) if NP is not None else ids


def sorted_rows(rows):
    """Rows as a sorted list of float32 values (the library keeps its own order, in float32)."""
    if NP is not None and isinstance(rows, NP.ndarray):
        rows = rows.tolist()
    return sorted(tuple(ctypes.c_float(x).value for x in r) for r in rows)


class SpyOnSetWater:
    """Records the WaterInput each spume_sim_set_water_particles call gets (then makes the call)."""

    def __enter__(self):
        self.calls = []
        self._real = spume._set_water_particles

        def spy(handle, input_ref):
            inp = input_ref._obj  # the WaterInput behind ctypes.byref
            self.calls.append({name: ctypes.cast(getattr(inp, name), ctypes.c_void_p).value
                               for name in ("positions", "velocities", "ids", "forces")})
            self.calls[-1]["count"] = inp.count
            return self._real(handle, input_ref)

        spume._set_water_particles = spy
        return self

    def __exit__(self, *exc):
        spume._set_water_particles = self._real
        return False


class TestHostWater(Errors):
    def test_water_source_names(self):
        for name, value in (("host", spume.WATER_SOURCE_HOST),
                            ("simulated", spume.WATER_SOURCE_SIMULATED),
                            ("HOST", spume.WATER_SOURCE_HOST)):
            with small_sim(cell_size=1.0 / 8.0, water_source=name) as sim:
                self.assertEqual(sim.desc.water_source, value, name)
        with small_sim(cell_size=1.0 / 8.0) as sim:
            self.assertEqual(sim.desc.water_source, spume.WATER_SOURCE_SIMULATED, "the default")
        with small_sim(cell_size=1.0 / 8.0, water_source=spume.WATER_SOURCE_HOST) as sim:
            self.assertEqual(sim.desc.water_source, spume.WATER_SOURCE_HOST)
        with self.assertRaises(ValueError):
            small_sim(water_source="flip")
        self.assertSpumeError(spume.ERR_INVALID_ARGUMENT, small_sim, water_source=7)

    def test_foam_on_a_host_wave_and_none_on_still_water(self):
        ids = host_ids()
        with host_sim() as sim:
            for step in range(1, 31):
                pos, vel = wave_frame(step * DT)
                sim.set_water_particles(pos, vel, ids=ids)
                sim.step(DT)
                w = sim.water()
                self.assertEqual(w.count, N_HOST)
            self.assertEqual(sorted_rows(w.positions), sorted_rows(pos), "the water is the host's")
            foam = sim.foam()
            st = sim.stats()
            print("\nhost wave, 30 steps: %d foam (spray %d, wave %d, surface %d, bubble %d)"
                  % ((foam.count,) + tuple(st.foam_by_kind)))
            self.assertGreater(foam.count, 0, "foam appears on the host's wave")
            self.assertEqual(st.foam_count, foam.count)
            self.assertEqual(st.water_count, N_HOST)
        with host_sim() as still:
            total = 0
            for step in range(1, 11):
                pos, vel = wave_frame(step * DT, drift=0.0, amplitude=0.0)
                still.set_water_particles(pos, vel, ids=ids)
                still.step(DT)
                total += still.foam().count
            self.assertEqual(total, 0, "still water makes no foam")

    def test_lists_without_ids_forces_and_radius(self):
        # Lists of triples work with or without numpy; forces and a radius are passed through.
        with host_sim() as sim:
            for step in range(1, 4):
                pos, vel = wave_lists(step * DT)
                forces = [(0.0, 0.0, 0.0)] * len(pos)
                sim.set_water_particles(pos, vel, forces=forces, particle_radius=0.01)
                sim.step(DT)
            self.assertEqual(sim.water().count, N_HOST)
            self.assertEqual(sorted_rows(sim.water().positions), sorted_rows(pos))
            sim.set_water_particles([], [])  # no water is water too
            sim.step(DT)
            self.assertEqual(sim.water().count, 0)

    def test_bad_water_is_refused_and_changes_nothing(self):
        ids = host_ids()
        with host_sim() as sim:
            e = self.assertSpumeError(spume.ERR_INVALID_ARGUMENT, sim.step, DT)
            self.assertIn("no water yet", e.message)
            e = self.assertSpumeError(spume.ERR_INVALID_ARGUMENT, sim.add_fluid_box,
                                      (0, 0, 0), (0.1, 0.1, 0.1))
            self.assertIn("from the host", e.message)
            self.assertSpumeError(spume.ERR_INVALID_ARGUMENT, sim.add_solid_box,
                                  (0, 0, 0), (0.1, 0.1, 0.1))
            self.assertSpumeError(spume.ERR_INVALID_ARGUMENT, sim.add_kill_box,
                                  (0, 0, 0), (0.1, 0.1, 0.1))
            pos, vel = wave_lists(DT)
            sim.set_water_particles(pos, vel, ids=ids)
            sim.step(DT)
            kept = sorted_rows(sim.water(copy=True).positions)

            half = N_HOST // 2
            bad = [list(p) for p in pos[:half]]
            bad[9][1] = float("nan")
            e = self.assertSpumeError(spume.ERR_INVALID_ARGUMENT, sim.set_water_particles,
                                      bad, vel[:half], ids=list(ids[:half]))
            self.assertIn("water particle 9", e.message)
            bad[9] = pos[9]
            bad[4][0] = -1.0
            e = self.assertSpumeError(spume.ERR_INVALID_ARGUMENT, sim.set_water_particles,
                                      bad, vel[:half])
            self.assertIn("water particle 4", e.message)
            self.assertIn("outside the domain", e.message)
            bad[4] = pos[4]
            dup = [int(i) for i in ids[:half]]
            dup[6] = dup[2]
            e = self.assertSpumeError(spume.ERR_INVALID_ARGUMENT, sim.set_water_particles,
                                      bad, vel[:half], ids=dup)
            self.assertIn("water particle 6", e.message)
            self.assertSpumeError(spume.ERR_CAPACITY_EXCEEDED, sim.set_water_particles,
                                  pos + [(0.1, 0.05, 0.1)], vel + [(0.0, 0.0, 0.0)])
            self.assertSpumeError(spume.ERR_INVALID_ARGUMENT, sim.set_water_particles,
                                  pos, vel, particle_radius=-1.0)
            # None of those replaced the water: a step with no new frame holds the last good one.
            sim.step(DT)
            w = sim.water()
            self.assertEqual(w.count, N_HOST)
            self.assertEqual(sorted_rows(w.positions), kept)

        with small_sim(cell_size=1.0 / 8.0) as own:
            e = self.assertSpumeError(spume.ERR_INVALID_ARGUMENT, own.set_water_particles,
                                      pos, vel)
            self.assertIn("runs its own water", e.message)

    def test_shape_errors_are_caught_before_the_library(self):
        pos, vel = wave_lists(DT)
        with host_sim() as sim, SpyOnSetWater() as spy:
            with self.assertRaises(ValueError) as cm:
                sim.set_water_particles(pos, vel[:-1])
            self.assertIn("velocities", str(cm.exception))
            with self.assertRaises(ValueError):
                sim.set_water_particles(pos, vel, ids=list(range(len(pos) - 1)))
            with self.assertRaises(ValueError):
                sim.set_water_particles(pos, vel, forces=vel[:3])
            with self.assertRaises(ValueError):
                sim.set_water_particles([(0.1, 0.1)], [(0.0, 0.0, 0.0)])
            with self.assertRaises(TypeError):
                sim.set_water_particles([(0.1, "a", 0.1)], [(0.0, 0.0, 0.0)])
            with self.assertRaises(TypeError):
                sim.set_water_particles(pos, vel, ids=[1.5] * len(pos))
            with self.assertRaises(ValueError):
                sim.set_water_particles(pos, vel, ids=[-1] * len(pos))
            if NP is not None:
                a = NP.array(pos, dtype=NP.float32)
                v = NP.array(vel, dtype=NP.float32)
                with self.assertRaises(ValueError):
                    sim.set_water_particles(a.reshape(-1), v)  # flat, not (N, 3)
                with self.assertRaises(ValueError):
                    sim.set_water_particles(a[:, :2], v[:, :2])
                with self.assertRaises(ValueError):
                    sim.set_water_particles(a, v[:-1])
                with self.assertRaises(ValueError):
                    sim.set_water_particles(a, v, ids=NP.arange(len(a)).reshape(-1, 1))
                with self.assertRaises(TypeError):
                    sim.set_water_particles(a, v, ids=NP.zeros(len(a)))  # float ids
            self.assertEqual(spy.calls, [], "the library was not called")

    def test_numpy_arrays_are_passed_without_copies(self):
        if NP is None:
            why = "SPUME_NO_NUMPY is set" if os.environ.get("SPUME_NO_NUMPY") else \
                "numpy is not importable"
            print("\nSKIP host water zero-copy: %s (the list path is tested)" % why,
                  file=sys.stderr)
            self.skipTest(why)
        pos, vel = wave_frame(DT)
        ids = host_ids()
        forces = NP.zeros_like(vel)
        with host_sim() as sim, SpyOnSetWater() as spy:
            # float32 (N, 3) C-contiguous and uint64 (N,): the library reads the arrays' memory.
            sim.set_water_particles(pos, vel, ids=ids, forces=forces)
            got = spy.calls[-1]
            self.assertEqual(got["count"], N_HOST)
            for name, a in (("positions", pos), ("velocities", vel), ("ids", ids),
                            ("forces", forces)):
                self.assertEqual(got[name], a.ctypes.data, name + " was copied")
            sim.step(DT)
            self.assertEqual(sorted_rows(sim.water().positions), sorted_rows(pos))
            # float64, a strided slice and int64 ids: converted once, and the same water arrives.
            pos2, vel2 = wave_frame(2 * DT)
            p64 = pos2.astype(NP.float64)
            wide = NP.zeros((N_HOST, 6), dtype=NP.float32)
            wide[:, ::2] = vel2
            strided = wide[:, ::2]
            self.assertFalse(strided.flags.c_contiguous)
            i64 = ids.astype(NP.int64)
            sim.set_water_particles(p64, strided, ids=i64)
            got = spy.calls[-1]
            self.assertNotEqual(got["positions"], p64.ctypes.data)
            self.assertNotEqual(got["velocities"], strided.ctypes.data)
            self.assertNotEqual(got["ids"], i64.ctypes.data)
            sim.step(DT)
            w = sim.water()
            self.assertEqual(sorted_rows(w.positions), sorted_rows(pos2))
            self.assertEqual(sorted_rows(w.velocities), sorted_rows(vel2))
            # Read-only arrays are fine (the library only reads), and a Fortran-order one too.
            ro = pos2.copy()
            ro.flags.writeable = False
            sim.set_water_particles(ro, NP.asfortranarray(vel2), ids=ids)
            self.assertEqual(spy.calls[-1]["positions"], ro.ctypes.data)
            sim.step(DT)
            self.assertEqual(sorted_rows(sim.water().velocities), sorted_rows(vel2))

    def test_host_wave_example(self):
        if NP is None:
            why = "SPUME_NO_NUMPY is set" if os.environ.get("SPUME_NO_NUMPY") else \
                "numpy is not importable"
            print("\nSKIP examples/host_wave.py: %s (it needs numpy)" % why, file=sys.stderr)
            self.skipTest(why)
        sys.path.insert(0, os.path.join(HERE, "..", "examples"))
        try:
            import host_wave
        finally:
            sys.path.pop(0)
        base = os.environ.get("SPUME_TEST_TMPDIR")
        if base:
            os.makedirs(base, exist_ok=True)
        out = tempfile.mkdtemp(prefix="spume-host-wave-", dir=base)
        try:
            counts = host_wave.main(["--frames", "30", "--particles", "20000", "--out", out])
            self.assertEqual(len(counts), 30)
            print("\nhost_wave.py: foam per frame %s" % counts)
            self.assertGreater(counts[-1], 0, "foam on the example's wave by the end")
            self.assertGreater(min(counts[-10:]), 0)
            for frame in (1, 30):
                path = os.path.join(out, "foam_%04d.ply" % frame)
                self.assertTrue(os.path.isfile(path), path)
            with open(os.path.join(out, "foam_0030.ply")) as f:
                lines = f.read().splitlines()
            self.assertEqual(lines[0], "ply")
            self.assertIn("element vertex %d" % counts[-1], lines)
            body = lines[lines.index("end_header") + 1:]
            self.assertEqual(len(body), counts[-1])
            x, y, z, kind = body[0].split()
            self.assertIn(int(kind), (spume.FOAM_KIND_SPRAY, spume.FOAM_KIND_WAVE,
                                      spume.FOAM_KIND_SURFACE, spume.FOAM_KIND_BUBBLE))
        finally:
            shutil.rmtree(out, ignore_errors=True)


class TestSceneFile(Errors):
    def test_scene_file_loads_and_errors_name_the_line(self):
        root = os.path.normpath(os.path.join(HERE, "..", "..", ".."))
        sim = spume.Simulation.from_scene_file(os.path.join(root, "scenes", "dam-break.toml"), "tiny")
        try:
            sim.step(DT)
        finally:
            sim.close()
        d = tempfile.mkdtemp()
        try:
            bad = os.path.join(d, "bad.toml")
            with open(bad, "w") as f:
                f.write("[sim]\nresolution = 16\n[foam]\nalpah = 1.0\n")
            e = self.assertSpumeError(spume.ERR_INVALID_ARGUMENT,
                                      spume.Simulation.from_scene_file, bad)
            self.assertIn("bad.toml:4:", e.message)
            self.assertIn("alpah", e.message)
        finally:
            shutil.rmtree(d)


class TestCheckpoint(Errors):
    def test_save_load_steps_on_identically_and_bad_files_are_refused(self):
        d = tempfile.mkdtemp(dir=os.environ.get("SPUME_TEST_TMPDIR"))
        try:
            path = os.path.join(d, "sim.spumeckp")
            with small_sim() as a:
                a.add_fluid_box((0, 0, 0), (0.2, 0.3, 0.5))
                for _ in range(10):
                    a.step(DT)
                a.save(path)
                self.assertFalse(os.path.exists(path + ".tmp"))
                with spume.Simulation.load(path) as b:
                    self.assertEqual(b.stats().step, 10)
                    for _ in range(10):
                        a.step(DT)
                        b.step(DT)
                    wa, wb = a.water(copy=True), b.water(copy=True)
                    self.assertGreater(wa.count, 0)
                    self.assertEqual([tuple(float(c) for c in p) for p in wa.positions],
                                     [tuple(float(c) for c in p) for p in wb.positions])
            with open(path, "r+b") as f:
                f.truncate(100)
            e = self.assertSpumeError(spume.ERR_INVALID_ARGUMENT, spume.Simulation.load, path)
            self.assertIn("truncated", e.message)
            e = self.assertSpumeError(spume.ERR_IO, spume.Simulation.load,
                                      os.path.join(d, "missing.spumeckp"))
            self.assertIn("missing.spumeckp", e.message)
        finally:
            shutil.rmtree(d, ignore_errors=True)


class TestLifetime(unittest.TestCase):
    def test_context_manager_and_close(self):
        with small_sim() as sim:
            sim.add_fluid_box((0, 0, 0), (0.1, 0.1, 0.1))
            self.assertFalse(sim.closed)
        self.assertTrue(sim.closed)
        with self.assertRaises(ValueError):
            sim.step(DT)
        with self.assertRaises(ValueError):
            sim.water()
        sim.close()  # twice is fine
        other = small_sim()
        other.close()
        self.assertTrue(other.closed)

    def test_views_go_stale(self):
        with small_sim() as sim:
            sim.add_fluid_box((0, 0, 0), (0.1, 0.1, 0.1))
            view = sim.water()
            kept = sim.water(copy=True)
            first = kept.positions[0]
            self.assertTrue(view.fresh)
            sim.step(DT)
            self.assertFalse(view.fresh)
            with self.assertRaises(spume.StaleViewError):
                view.positions
            self.assertTrue(kept.fresh)
            self.assertEqual(tuple(float(x) for x in kept.positions[0]),
                             tuple(float(x) for x in first))
            self.assertEqual(len(kept.positions), kept.count)


class TestBuffers(unittest.TestCase):
    def _scene(self):
        sim = small_sim()
        sim.add_fluid_box((0, 0, 0), (0.2, 0.3, 0.5))
        sim.set_camera(spume.Camera.look_at((0.25, 0.25, 1.5), (0.25, 0.25, 0.25), width=320,
                                            height=240))
        for _ in range(12):
            sim.step(DT)
        return sim

    def test_list_path(self):
        with self._scene() as sim:
            w = sim.water(use_numpy=False)
            self.assertFalse(w.is_numpy)
            self.assertIsInstance(w.positions, list)
            self.assertEqual(len(w.positions), w.count)
            self.assertIsInstance(w.positions[0], tuple)
            self.assertEqual(len(w.positions[0]), 3)
            self.assertIsInstance(w.positions[0][0], float)
            self.assertEqual(len(w.velocities), w.count)
            self.assertIsInstance(w.ids[0], int)
            if w.angular_velocities is not None:  # NULL until that stage is in
                self.assertEqual(len(w.angular_velocities), w.count)
            foam = sim.foam(use_numpy=False)
            for name in ("positions", "velocities", "lifetimes", "kinds", "angular_speeds",
                         "ids"):
                self.assertIsInstance(getattr(foam, name), list)
                self.assertEqual(len(getattr(foam, name)), foam.count)
            recs = sim.copy_foam(use_numpy=False)
            self.assertEqual(len(recs), foam.count)
            for r, p, i, k in zip(recs, foam.positions, foam.ids, foam.kinds):
                self.assertIsInstance(r, spume.FoamRecord)
                self.assertEqual((r.position, r.id, r.kind), (p, i, k))
            info, rows = sim.screen_map(spume.SCREEN_MAP_CURVATURE, use_numpy=False)
            self.assertEqual((len(rows), len(rows[0])), (info.height, info.width))

    def test_baseline_foam(self):
        with self._scene() as sim:
            with self.assertRaises(spume.SpumeError) as cm:
                sim.baseline_foam()
            self.assertEqual(cm.exception.status, spume.ERR_NOT_FOUND)
            self.assertIn("compare_baseline", cm.exception.message)
        sim = small_sim(compare_baseline=1)
        with sim:
            sim.add_fluid_box((0, 0, 0), (0.2, 0.3, 0.5))
            sim.set_camera(spume.Camera.look_at((0.25, 0.25, 1.5), (0.25, 0.25, 0.25),
                                                width=320, height=240))
            for _ in range(12):
                sim.step(DT)
            base = sim.baseline_foam()
            self.assertIsInstance(base, spume.FoamView)
            self.assertEqual(len(base.ids), base.count)
            raw = FoamBufferOf(sim, spume._get_baseline_foam_buffer)
            self.assertEqual(base.count, raw.count)
            if NP is not None and base.count:
                p = base.positions
                self.assertFalse(p.flags.owndata or p.flags.writeable, "a read-only view")
                self.assertEqual(p.__array_interface__["data"][0],
                                 ctypes.cast(raw.positions, ctypes.c_void_p).value)
                self.assertEqual(p.shape, (base.count, 3))
                c = sim.baseline_foam(copy=True)
                self.assertTrue(NP.array_equal(c.positions, p))
            sim.step(DT)
            if base.count:
                with self.assertRaises(spume.StaleViewError):
                    base.positions

    def test_numpy_views(self):
        if NP is None:
            why = "SPUME_NO_NUMPY is set" if os.environ.get("SPUME_NO_NUMPY") else \
                "numpy is not importable"
            print("\nSKIP numpy views: %s (the list path is tested)" % why, file=sys.stderr)
            self.skipTest(why)
        with self._scene() as sim:
            w = sim.water()
            self.assertTrue(w.is_numpy)
            p = w.positions
            self.assertIsInstance(p, NP.ndarray)
            self.assertEqual(p.dtype, NP.float32)
            self.assertEqual(p.shape, (w.count, 3))
            self.assertFalse(p.flags.owndata, "a view, not a copy")
            self.assertFalse(p.flags.writeable, "views of the library's memory are read-only")
            buf = sim.water(use_numpy=False)
            # The view points at the library's buffer itself.
            self.assertEqual(p.__array_interface__["data"][0],
                             ctypes.cast(buf._buf.positions, ctypes.c_void_p).value)
            ids = w.ids
            self.assertEqual(ids.dtype, NP.uint64)
            self.assertEqual(ids.shape, (w.count,))
            # The same data through the list path.
            self.assertEqual([tuple(r) for r in p.tolist()], buf.positions)
            self.assertEqual([tuple(r) for r in w.velocities.tolist()], buf.velocities)
            self.assertEqual(ids.tolist(), buf.ids)
            c = sim.water(copy=True)
            self.assertTrue(c.positions.flags.writeable)
            self.assertTrue(NP.array_equal(c.positions, p))
            self.assertNotEqual(c.positions.__array_interface__["data"][0],
                                p.__array_interface__["data"][0])
            foam = sim.foam()
            lfoam = sim.foam(use_numpy=False)
            self.assertEqual(foam.positions.shape, (foam.count, 3))
            self.assertEqual(foam.kinds.dtype, NP.uint32)
            self.assertEqual(foam.ids.dtype, NP.uint64)
            for name in ("positions", "velocities"):
                self.assertEqual([tuple(r) for r in getattr(foam, name).tolist()],
                                 getattr(lfoam, name))
            for name in ("lifetimes", "kinds", "angular_speeds", "ids"):
                self.assertEqual(getattr(foam, name).tolist(), getattr(lfoam, name))
            cf = sim.copy_foam()
            self.assertEqual(cf.dtype.itemsize, 48)
            self.assertEqual(cf.dtype.names, ("position", "velocity", "lifetime", "kind",
                                              "angular_speed", "reserved", "id"))
            self.assertEqual(len(cf), foam.count)
            self.assertTrue(NP.array_equal(cf["position"], foam.positions))
            self.assertTrue(NP.array_equal(cf["id"], foam.ids))
            info, depth = sim.screen_map()
            self.assertEqual(depth.shape, (info.height, info.width))
            self.assertEqual(depth.dtype, NP.float32)
            _, rows = sim.screen_map(use_numpy=False)
            self.assertEqual([list(r) for r in depth.tolist()], rows)
            # A 4x4 numpy matrix (translation in column 3) is accepted as a transform.
            solid = sim.add_solid_sphere((0.4, 0.4, 0.4), 0.02)
            m = NP.eye(4, dtype=NP.float32)
            m[:3, 3] = (0.0, 0.0, 0.002)
            sim.set_solid_transform(solid, m)
            sim.add_solid_mesh(NP.array([(0.30, 0.30, 0.10), (0.40, 0.30, 0.10),
                                         (0.30, 0.40, 0.10), (0.30, 0.30, 0.20)]),
                               NP.array([(0, 2, 1), (0, 1, 3), (0, 3, 2), (1, 2, 3)]))
            sim.step(DT)


if __name__ == "__main__":
    print("spume %s from %s, numpy %s" % (
        spume.version(), spume.LIBRARY_PATH, NP.__version__ if NP is not None else "not used"))
    unittest.main(verbosity=2)
