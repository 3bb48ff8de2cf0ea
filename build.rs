//! Generates the C header into OUT_DIR (the committed include/spume.h is checked against it by a
//! test), gives the shared library its SONAME, and writes the CMake package's version file.

fn main() {
    // Only the C ABI module is read: nothing outside src/ffi can leak into the header.
    println!("cargo:rerun-if-changed=src/ffi");
    println!("cargo:rerun-if-changed=cbindgen.toml");
    let dir = std::env::var("CARGO_MANIFEST_DIR").expect("CARGO_MANIFEST_DIR");
    let out = std::env::var("OUT_DIR").expect("OUT_DIR");
    let config =
        cbindgen::Config::from_file(format!("{dir}/cbindgen.toml")).expect("cbindgen.toml");
    cbindgen::Builder::new()
        .with_src(format!("{dir}/src/ffi/mod.rs"))
        .with_config(config)
        .generate()
        .expect("cbindgen could not generate the header")
        .write_to_file(format!("{out}/spume.h"));
    write_cmake_version_file(&out);
    // `cargo build`: an unversioned SONAME, so programs linked with -lspume then load the
    // libspume.so shipped next to them, with no symlink to make (cargo writes only libspume.so).
    // The ABI is versioned at run time too (spume_abi_version, the descs' struct_size and
    // abi_version). `cargo cinstall` (cargo-c) passes its own -soname libspume.so.0 and installs the
    // links; cargo would put this one after it on the link line (the last -soname wins), so it is
    // left out there: cargo-c sets CARGO_C_CARGO in its environment, which build scripts inherit.
    println!("cargo:rerun-if-env-changed=CARGO_C_CARGO");
    let cargo_c = std::env::var_os("CARGO_C_CARGO").is_some();
    let linux = std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux");
    if linux && !cargo_c {
        println!("cargo:rustc-cdylib-link-arg=-Wl,-soname,libspume.so");
    }
    // -z nodelete: dlclose leaves the library mapped. rayon's work stealing allocates
    // crossbeam-epoch's global collector in a static that nothing frees; unmapping the library
    // lost it (11 KB per dlopen/dlclose, definite in valgrind). Mapped, it is made once.
    if linux {
        println!("cargo:rustc-cdylib-link-arg=-Wl,-z,nodelete");
    }
}

/// OUT_DIR/cmake/spumeConfigVersion.cmake, which `cargo cinstall` installs next to
/// cmake/spumeConfig.cmake ([package.metadata.capi.install.data] in Cargo.toml). Before 1.0 a minor
/// version may break the API: find_package(spume 0.1) accepts 0.1.x (x >= the requested patch) only.
fn write_cmake_version_file(out: &str) {
    let version = std::env::var("CARGO_PKG_VERSION").expect("CARGO_PKG_VERSION");
    let major = std::env::var("CARGO_PKG_VERSION_MAJOR").expect("CARGO_PKG_VERSION_MAJOR");
    let minor = std::env::var("CARGO_PKG_VERSION_MINOR").expect("CARGO_PKG_VERSION_MINOR");
    let bits: u32 = std::env::var("CARGO_CFG_TARGET_POINTER_WIDTH")
        .ok()
        .and_then(|w| w.parse().ok())
        .unwrap_or(64);
    let bytes = bits / 8;
    let text = format!(
        r#"# spume {version}: written by spume's build.rs, installed by `cargo cinstall`.
# find_package(spume X.Y) accepts this package when it is not older than X.Y and, before 1.0, has
# the same major and minor version (from 1.0, the same major version).
set(PACKAGE_VERSION "{version}")
set(PACKAGE_VERSION_COMPATIBLE FALSE)
set(PACKAGE_VERSION_EXACT FALSE)
if(PACKAGE_FIND_VERSION)
  if(NOT PACKAGE_VERSION VERSION_LESS PACKAGE_FIND_VERSION)
    if({major} EQUAL 0)
      if(PACKAGE_FIND_VERSION_MAJOR EQUAL 0 AND PACKAGE_FIND_VERSION_MINOR EQUAL {minor})
        set(PACKAGE_VERSION_COMPATIBLE TRUE)
      endif()
    elseif(PACKAGE_FIND_VERSION_MAJOR EQUAL {major})
      set(PACKAGE_VERSION_COMPATIBLE TRUE)
    endif()
  endif()
  if(PACKAGE_FIND_VERSION VERSION_EQUAL PACKAGE_VERSION)
    set(PACKAGE_VERSION_EXACT TRUE)
  endif()
else()
  set(PACKAGE_VERSION_COMPATIBLE TRUE)
endif()
# A {bits}-bit library: a project built for another pointer size cannot use it.
if(CMAKE_SIZEOF_VOID_P AND NOT CMAKE_SIZEOF_VOID_P EQUAL {bytes})
  set(PACKAGE_VERSION "${{PACKAGE_VERSION}} ({bits}-bit)")
  set(PACKAGE_VERSION_UNSUITABLE TRUE)
endif()
"#
    );
    let dir = std::path::Path::new(out).join("cmake");
    std::fs::create_dir_all(&dir).expect("create OUT_DIR/cmake");
    std::fs::write(dir.join("spumeConfigVersion.cmake"), text)
        .expect("write OUT_DIR/cmake/spumeConfigVersion.cmake");
}
