"""Build of the spume wheel: cargo builds libspume.so, which goes inside the `spume` package.

`pip install ./bindings/python` runs this in place (pip builds local directories in-tree since
21.3): the crate is ../../Cargo.toml from here. build_py runs `cargo build --release --lib` (cargo's
target directory: $CARGO_TARGET_DIR, else the crate's target/), takes the cdylib's path from
cargo's own report of what it built, and copies it to spume/libspume.so in the build folder (never
into the source tree). The wheel is tagged py3-none-<platform>: it carries a native library but no
Python extension, so any Python 3 on that platform can load it with ctypes. A missing cargo, a
missing crate or a failed build stops the build with a message; nothing falls back to a library
found elsewhere.
"""

import json
import os
import re
import shutil
import subprocess
import sys

from setuptools import setup
from setuptools.command.bdist_wheel import bdist_wheel
from setuptools.command.build_py import build_py
from setuptools.dist import Distribution

HERE = os.path.dirname(os.path.abspath(__file__))
CRATE_DIR = os.path.normpath(os.path.join(HERE, "..", ".."))
MANIFEST = os.path.join(CRATE_DIR, "Cargo.toml")
LIB_NAME = {"darwin": "libspume.dylib", "win32": "spume.dll"}.get(sys.platform, "libspume.so")


def fail(message):
    sys.exit("spume build: " + message)


def crate_version():
    if not os.path.isfile(MANIFEST):
        fail("the spume crate is not at %s: build the package from a spume checkout "
             "(pip install ./bindings/python), not from a copy of bindings/python alone"
             % MANIFEST)
    with open(MANIFEST, encoding="utf-8") as f:
        text = f.read()
    package = text.split("[package]", 1)[-1].split("\n[", 1)[0]
    m = re.search(r'^version\s*=\s*"([^"]+)"', package, re.M)
    if not m:
        fail("no version in the [package] table of %s" % MANIFEST)
    return m.group(1)


def cargo_build():
    """Runs cargo; returns the path of the cdylib it reports."""
    cargo = os.environ.get("CARGO") or shutil.which("cargo")
    if not cargo:
        fail("cargo not found on PATH (nor $CARGO): install a Rust toolchain "
             "(https://rustup.rs) to build libspume")
    cmd = [cargo, "build", "--release", "--lib", "--manifest-path", MANIFEST,
           "--message-format=json-render-diagnostics"]
    print("spume build: " + " ".join(cmd), file=sys.stderr, flush=True)
    proc = subprocess.run(cmd, cwd=CRATE_DIR, stdout=subprocess.PIPE)  # diagnostics on stderr
    if proc.returncode != 0:
        fail("`%s` failed (exit status %d; its messages are above)"
             % (" ".join(cmd), proc.returncode))
    found = []
    for line in proc.stdout.decode("utf-8", "replace").splitlines():
        try:
            msg = json.loads(line)
        except ValueError:
            continue
        if msg.get("reason") != "compiler-artifact" or msg.get("target", {}).get("name") != "spume":
            continue
        if "cdylib" not in msg["target"].get("crate_types", []):
            continue
        found += [p for p in msg.get("filenames", []) if os.path.basename(p) == LIB_NAME]
    if len(found) != 1 or not os.path.isfile(found[0]):
        fail("cargo did not report one %s for the spume cdylib (got %r): is crate-type "
             "\"cdylib\" still in %s?" % (LIB_NAME, found, MANIFEST))
    return found[0]


class BuildPy(build_py):
    """build_py, then the library next to the package's __init__.py in the build folder."""

    def run(self):
        super().run()
        lib = cargo_build()
        dest = os.path.join(self.build_lib, "spume", LIB_NAME)
        self.mkpath(os.path.dirname(dest))
        shutil.copyfile(lib, dest)  # a plain copy, not copy_file's update check on mtimes
        print("spume build: %s -> %s" % (lib, dest), file=sys.stderr)

    def get_outputs(self, include_bytecode=True):
        return super().get_outputs(include_bytecode) + [
            os.path.join(self.build_lib, "spume", LIB_NAME)]


class BinaryDistribution(Distribution):
    """Not pure: the wheel goes to platlib and gets a platform tag."""

    def has_ext_modules(self):
        return True


class BdistWheel(bdist_wheel):
    """py3-none-<platform>: a native library loaded by ctypes, no CPython ABI."""

    def finalize_options(self):
        super().finalize_options()
        self.root_is_pure = False

    def get_tag(self):
        _, _, plat = super().get_tag()
        return "py3", "none", plat


setup(
    version=crate_version(),
    distclass=BinaryDistribution,
    cmdclass={"build_py": BuildPy, "bdist_wheel": BdistWheel},
    zip_safe=False,
)
