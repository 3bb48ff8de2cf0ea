//! libFuzzer target over the C API: each input is one sequence of spume_* calls, decoded and
//! checked by the harness the stable proptest driver runs (tests/fuzz/harness.rs). A broken
//! invariant panics, which libFuzzer reports as a crash and saves under fuzz/artifacts/capi/.
#![no_main]

#[path = "../../tests/fuzz/harness.rs"]
mod harness;

libfuzzer_sys::fuzz_target!(|data: &[u8]| {
    harness::run(data);
});
