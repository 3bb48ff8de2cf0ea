//! The committed header is what cbindgen generates from src/ffi, and it compiles as C99 and C++.
//! Re-bless after an ABI change with `SPUME_BLESS_HEADER=1 cargo test --test header`.

use std::path::Path;
use std::process::Command;

const GENERATED: &str = include_str!(concat!(env!("OUT_DIR"), "/spume.h"));

fn committed_path() -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("include/spume.h")
}

#[test]
fn committed_header_matches_the_generated_one() {
    let path = committed_path();
    if std::env::var_os("SPUME_BLESS_HEADER").is_some() {
        std::fs::write(&path, GENERATED).unwrap();
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == GENERATED,
        "include/spume.h differs from what cbindgen generates from src/ffi: run \
         `SPUME_BLESS_HEADER=1 cargo test --test header` and commit include/spume.h"
    );
}

#[test]
fn every_name_in_the_header_is_prefixed() {
    for line in GENERATED.lines() {
        if let Some(rest) = line.strip_prefix("#define ") {
            let name = rest.split([' ', '(']).next().unwrap_or("");
            assert!(
                name.starts_with("SPUME_"),
                "unprefixed macro in spume.h: {name}"
            );
        }
        if line.starts_with("typedef ") {
            // The name a typedef declares is the last Spume* / spume_* word on the line.
            assert!(
                line.contains(" Spume") || line.contains("(*Spume") || line.contains(" spume_"),
                "unprefixed type in spume.h: {line}"
            );
        }
    }
}

fn compiles(compiler: &str, args: &[&str]) {
    let dir = std::env::temp_dir().join(format!("spume-header-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let src = dir.join("use_header.c");
    // Included twice: the include guard must hold.
    std::fs::write(
        &src,
        "#include \"spume.h\"\n#include \"spume.h\"\nint main(void) { SpumeSimDesc d; \
         return SPUME_SIM_DESC_INIT(&d) == SPUME_OK ? 0 : 1; }\n",
    )
    .unwrap();
    let include = Path::new(env!("CARGO_MANIFEST_DIR")).join("include");
    let out = Command::new(compiler)
        .args(args)
        .arg("-Wall")
        .arg("-Wextra")
        .arg("-Werror")
        .arg("-pedantic")
        .arg("-I")
        .arg(&include)
        .arg("-c")
        .arg(&src)
        .arg("-o")
        .arg(dir.join(format!("{compiler}.o")))
        .output()
        .unwrap_or_else(|e| panic!("could not run {compiler}: {e} (install a C/C++ compiler)"));
    assert!(
        out.status.success(),
        "{compiler} {args:?} rejected include/spume.h:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn header_compiles_as_c99() {
    compiles("cc", &["-std=c99"]);
}

#[test]
fn header_compiles_as_cpp() {
    compiles("c++", &["-x", "c++", "-std=c++11"]);
}
