//! Generates the C header into OUT_DIR (the committed include/spume.h is checked against it by a
//! test) and gives the shared library its SONAME.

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
    // An unversioned SONAME: programs linked with -lspume then load the libspume.so shipped next to
    // them, with no symlink to make (cargo writes only libspume.so). The ABI is versioned at run
    // time instead (spume_abi_version, the descs' struct_size and abi_version).
    if std::env::var("CARGO_CFG_TARGET_OS").as_deref() == Ok("linux") {
        println!("cargo:rustc-cdylib-link-arg=-Wl,-soname,libspume.so");
    }
}
