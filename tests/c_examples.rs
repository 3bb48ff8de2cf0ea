//! The C examples in examples/c/ as tests: each is compiled with the system C compiler (`cc`, C99,
//! -Wall -Wextra -Werror -pedantic) against the committed include/spume.h, linked against the
//! libspume.so cargo built for this test run, and run; it must exit 0.
//!
//! `cargo test` builds every crate type of the library (cdylib included) before the integration
//! tests run, but leaves them in target/<profile>/deps/, next to this test's executable: only
//! `cargo build` copies libspume.so up to target/<profile>/, and that copy may be stale or built
//! with another profile. So the examples link deps/libspume.so, the library of this very run.

#![cfg(target_os = "linux")] // libspume.so and -rpath are Linux-specific here

use std::path::{Path, PathBuf};
use std::process::Command;

fn manifest_dir() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// target/<profile>/deps/: this executable is target/<profile>/deps/c_examples-HASH, and cargo
/// built the cdylib for this run beside it.
fn library_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("path of the test executable");
    let dir = exe
        .parent()
        .expect("the test executable is in target/<profile>/deps/")
        .to_path_buf();
    let lib = dir.join("libspume.so");
    assert!(
        lib.is_file(),
        "{} does not exist: cargo test should have built the cdylib next to the test executable \
         (crate-type = [\"cdylib\", ...] in Cargo.toml)",
        lib.display()
    );
    dir
}

/// Where the examples are built (under CARGO_TARGET_TMPDIR).
fn build_dir() -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("c_examples");
    std::fs::create_dir_all(&dir).expect("create the build directory");
    dir
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

/// Compiles examples/c/<name>.c, runs it, and fails with its output unless it exits 0.
fn run_example(name: &str) {
    let lib_dir = library_dir();
    let link = [
        "-L".to_string(),
        lib_dir.display().to_string(),
        "-lspume".into(),
        "-lm".into(),
        format!("-Wl,-rpath,{}", lib_dir.display()),
    ];
    run_with(name, &link);
}

/// Compiles examples/c/<name>.c with `flags` after the source, runs it, and fails with its
/// output unless it exits 0.
fn run_with(name: &str, flags: &[String]) {
    let source = manifest_dir().join("examples/c").join(format!("{name}.c"));
    let exe = build_dir().join(name);

    let compile = Command::new("cc")
        .args(["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-g"])
        .arg("-I")
        .arg(manifest_dir().join("include"))
        .arg(&source)
        .arg("-o")
        .arg(&exe)
        .args(flags)
        .output()
        .unwrap_or_else(|e| panic!("could not run cc: {e} (install a C compiler)"));
    assert!(
        compile.status.success(),
        "cc could not build {}:\n{}{}",
        source.display(),
        text(&compile.stdout),
        text(&compile.stderr)
    );

    // cargo runs tests with target/<profile>/ first in LD_LIBRARY_PATH, which the loader searches
    // before the executable's RUNPATH: the example would load that (possibly stale) copy of
    // libspume.so instead of this run's. Without it, the rpath decides.
    // No timeout: the examples are small and end by themselves; a hang is a bug to see.
    let run = Command::new(&exe)
        .env_remove("LD_LIBRARY_PATH")
        .env("SPUME_CHECKPOINT_DIR", build_dir())
        .output()
        .unwrap_or_else(|e| panic!("could not run {}: {e}", exe.display()));
    assert!(
        run.status.success(),
        "{name} failed ({}).\n--- stdout ---\n{}\n--- stderr ---\n{}",
        run.status,
        text(&run.stdout),
        text(&run.stderr)
    );
}

#[test]
fn hello_foam() {
    run_example("hello_foam");
}

#[test]
fn camera_conventions() {
    run_example("camera_conventions");
}

#[test]
fn error_handling() {
    run_example("error_handling");
}

#[test]
fn moving_solids() {
    run_example("moving_solids");
}

#[test]
fn host_water() {
    run_example("host_water");
}

#[test]
fn numerical_guard() {
    run_example("numerical_guard");
}

/// Not linked against the library: it dlopen()s this run's libspume.so 200 times.
#[test]
fn dlopen_threads() {
    let lib = library_dir().join("libspume.so");
    let def = format!("-DSPUME_LIBRARY_PATH=\"{}\"", lib.display());
    run_with("dlopen_threads", &[def, "-ldl".into(), "-lpthread".into()]);
}

#[test]
fn checkpoint() {
    run_example("checkpoint");
}
