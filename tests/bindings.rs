//! The C++ and Python bindings (bindings/) against the libspume.so cargo built for this run.
//!
//! Each test runs its binding's own test program and fails if it fails. A missing compiler or
//! interpreter is a failure with a message, not a pass. Build outputs go under
//! CARGO_TARGET_TMPDIR.

#![cfg(target_os = "linux")]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// The libspume.so cargo built with this test. `cargo test` writes the cdylib next to the test
/// executable (target/<profile>/deps/) and does not copy it up to target/<profile>/ (only
/// `cargo build` does, so a libspume.so there may be missing or from another profile): take the
/// one in deps/, else the one in its parent.
fn built_library() -> PathBuf {
    let exe = std::env::current_exe().expect("current_exe");
    let deps = exe
        .parent()
        .expect("the test executable is in target/<profile>/deps");
    let candidates = [
        deps.join("libspume.so"),
        deps.parent()
            .map(|p| p.join("libspume.so"))
            .unwrap_or_default(),
    ];
    candidates
        .iter()
        .find(|p| p.is_file())
        .cloned()
        .unwrap_or_else(|| {
            panic!(
                "libspume.so not found at {:?}: cargo should build the cdylib with the tests \
                 (crate-type in Cargo.toml)",
                candidates
            )
        })
}

/// A fresh directory for one test's outputs.
fn out_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("bindings")
        .join(name);
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("create {}: {e}", dir.display()));
    dir
}

/// Runs a command; a program that cannot be started fails the test with `missing`.
fn run(cmd: &mut Command, missing: &str) -> Output {
    cmd.output()
        .unwrap_or_else(|e| panic!("{missing} ({:?}: {e})", cmd.get_program()))
}

fn show(out: &Output) -> String {
    format!(
        "exit status: {}\n--- stdout ---\n{}\n--- stderr ---\n{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    )
}

#[test]
fn cpp_binding_test_program_passes() {
    let lib = built_library();
    let dir = out_dir("cpp");
    // The SONAME is libspume.so (build.rs): the rpath to the library's directory is enough.
    let lib_dir = lib.parent().expect("library directory").to_path_buf();
    let exe = dir.join("test_spume");
    let compile = run(
        Command::new("c++")
            .args([
                "-std=c++17",
                "-Wall",
                "-Wextra",
                "-Werror",
                "-pedantic",
                "-O1",
            ])
            .arg("-I")
            .arg(root().join("include"))
            .arg("-I")
            .arg(root().join("bindings/cpp"))
            .arg(root().join("bindings/cpp/test_spume.cpp"))
            .arg("-o")
            .arg(&exe)
            .arg(&lib)
            .arg(format!("-Wl,-rpath,{}", lib_dir.display())),
        "c++ not found: install a C++17 compiler (g++ or clang++ as `c++`) to test bindings/cpp",
    );
    assert!(
        compile.status.success(),
        "c++ rejected bindings/cpp/test_spume.cpp:\n{}",
        show(&compile)
    );
    let out = run(
        // Without cargo's LD_LIBRARY_PATH, which the loader searches before the rpath (stale copies).
        Command::new(&exe)
            .env_remove("LD_LIBRARY_PATH")
            .env("SPUME_SOURCE_DIR", root())
            .env("SPUME_TEST_TMPDIR", &dir),
        "could not run the compiled C++ test",
    );
    println!("{}", show(&out));
    assert!(
        out.status.success(),
        "bindings/cpp/test_spume.cpp failed:\n{}",
        show(&out)
    );
}

fn python_test(lib: &Path, tmp: &Path, no_numpy: bool) -> Output {
    let mut cmd = Command::new("python3");
    cmd.arg(root().join("bindings/python/tests/test_spume.py"))
        .current_dir(root())
        .env("SPUME_LIBRARY", lib)
        .env("PYTHONPATH", root().join("bindings/python"))
        .env("PYTHONDONTWRITEBYTECODE", "1") // no __pycache__ in the source tree
        .env("SPUME_INCLUDE_DIR", root().join("include"))
        .env("SPUME_TEST_TMPDIR", tmp);
    if no_numpy {
        cmd.env("SPUME_NO_NUMPY", "1");
    } else {
        cmd.env_remove("SPUME_NO_NUMPY");
    }
    run(
        &mut cmd,
        "python3 not found: install Python 3 (numpy optional) to test bindings/python",
    )
}

#[test]
fn python_binding_tests_pass() {
    let lib = built_library();
    let tmp = out_dir("python");
    let out = python_test(&lib, &tmp, false);
    println!("{}", show(&out));
    assert!(
        out.status.success(),
        "bindings/python/tests/test_spume.py failed:\n{}",
        show(&out)
    );
    // With numpy installed the list path is tested too, but also run it as numpy-less hosts do.
    let has_numpy = run(
        Command::new("python3").args(["-c", "import numpy"]),
        "python3 not found",
    )
    .status
    .success();
    if has_numpy {
        let out = python_test(&lib, &tmp, true);
        println!("{}", show(&out));
        assert!(
            out.status.success(),
            "bindings/python/tests/test_spume.py failed with SPUME_NO_NUMPY=1:\n{}",
            show(&out)
        );
    }
}
