//! The C API fuzz harness: one byte string decodes into one sequence of C API calls with valid
//! and hostile arguments (NULLs, NaN and infinities, huge and negative numbers, unknown enums and
//! ids, struct_size values that cut fields, scene files with mutated text), each call checked:
//!
//! - no panic, no abort: every call returns a defined status, never SPUME_ERR_PANICKED;
//! - a refused call (any status but SPUME_OK) leaves the simulation as it was: the same
//!   `spume_sim_state_hash`, the same stats, the same buffer generation, and a message in
//!   `spume_last_error`; a read-only call changes nothing whatever it returns;
//! - the buffers agree with their counts: pointers NULL exactly when the count is 0, a copy equal to
//!   the view, ids unique, kinds known, values finite while the numerical guard is on;
//! - the same bytes give the same final hashes (the driver replays cases to check it).
//!
//! Shared by the stable proptest driver (`tests/fuzz_capi.rs`) and the coverage-guided libFuzzer
//! target (`fuzz/fuzz_targets/capi.rs`, nightly). Arrays handed to the library always hold the
//! count the call is given, except counts the library must refuse before reading (so AddressSanitizer
//! reports only the library's own out-of-bounds reads). Everything `unsafe` here is the harness
//! calling the C API the way a C host does.

#![allow(clippy::missing_safety_doc, dead_code)]

use spume::ffi::*;
use std::ffi::{c_char, c_void, CStr, CString};
use std::mem::size_of;
use std::sync::atomic::{AtomicU64, Ordering};

/// What one run did (the driver adds them up).
#[derive(Clone, Debug, Default)]
pub struct Tally {
    /// C calls made.
    pub calls: u64,
    /// Calls that returned SPUME_OK.
    pub ok: u64,
    /// Calls per status (index = status code, 0..=10; 11 = anything else, which fails the run).
    pub by_status: [u64; 12],
    /// Simulations created (from a desc or a scene file).
    pub created: u64,
    /// Steps that returned SPUME_OK.
    pub steps: u64,
    /// Final state hash of every simulation alive at the end, in slot order.
    pub final_hashes: Vec<u64>,
    /// Per call: (made, returned SPUME_OK).
    pub by_call: std::collections::BTreeMap<&'static str, (u64, u64)>,
}

impl Tally {
    pub fn add(&mut self, o: &Tally) {
        self.calls += o.calls;
        self.ok += o.ok;
        for i in 0..12 {
            self.by_status[i] += o.by_status[i];
        }
        self.created += o.created;
        self.steps += o.steps;
        for (k, v) in &o.by_call {
            let e = self.by_call.entry(k).or_default();
            e.0 += v.0;
            e.1 += v.1;
        }
    }
}

/// Reads choices from the fuzz bytes; past the end every read is 0 (the first choice).
struct Bytes<'a> {
    data: &'a [u8],
    pos: usize,
}

const F32S: [f32; 26] = [
    0.0,
    -0.0,
    1.0,
    -1.0,
    0.5,
    0.25,
    0.1,
    2.0,
    10.0,
    1e-3,
    0.05,
    3.0,
    1e-30,
    1e30,
    -1e30,
    1e6,
    -1e6,
    f32::MAX,
    f32::MIN,
    f32::MIN_POSITIVE,
    1e-45,
    f32::NAN,
    f32::INFINITY,
    f32::NEG_INFINITY,
    -0.5,
    100.0,
];

const U32S: [u32; 22] = [
    0,
    1,
    2,
    3,
    4,
    7,
    8,
    16,
    64,
    255,
    256,
    1000,
    1024,
    1025,
    65535,
    65536,
    65537,
    i32::MAX as u32,
    1 << 31,
    u32::MAX - 1,
    u32::MAX,
    5,
];

impl<'a> Bytes<'a> {
    fn byte(&mut self) -> u8 {
        let b = self.data.get(self.pos).copied().unwrap_or(0);
        self.pos += 1;
        b
    }
    fn done(&self) -> bool {
        self.pos >= self.data.len()
    }
    /// 0..n (n <= 256).
    fn below(&mut self, n: usize) -> usize {
        self.byte() as usize % n
    }
    fn chance(&mut self, one_in: u8) -> bool {
        self.byte() % one_in == 0
    }
    fn raw_u32(&mut self) -> u32 {
        u32::from_le_bytes([self.byte(), self.byte(), self.byte(), self.byte()])
    }
    fn raw_u64(&mut self) -> u64 {
        (self.raw_u32() as u64) | ((self.raw_u32() as u64) << 32)
    }
    /// A hostile f32: the usual suspects, or any bit pattern.
    fn f32(&mut self) -> f32 {
        let b = self.byte();
        if b < 230 {
            F32S[b as usize % F32S.len()]
        } else {
            f32::from_bits(self.raw_u32())
        }
    }
    /// A hostile u32.
    fn u32(&mut self) -> u32 {
        let b = self.byte();
        if b < 230 {
            U32S[b as usize % U32S.len()]
        } else {
            self.raw_u32()
        }
    }
    /// An enum-like value: mostly the valid range 0..n, then its edges and beyond.
    fn enum_u32(&mut self, n: u32) -> u32 {
        match self.below(8) {
            0 => n,
            1 => self.u32(),
            _ => self.below(n as usize) as u32,
        }
    }
    /// A fraction for placing points in the domain: mostly in [0, 1], sometimes outside.
    fn frac(&mut self) -> f32 {
        let b = self.byte();
        match b {
            0..=199 => b as f32 / 199.0,
            200..=219 => -0.5 + (b - 200) as f32 * 0.02,
            220..=239 => 1.0 + (b - 220) as f32 * 0.05,
            _ => self.f32(),
        }
    }
    /// struct_size values: ours, and ones that cut fields, are too small, or too big.
    fn struct_size(&mut self, own: usize) -> usize {
        match self.below(24) {
            0 => 0,
            1 => 1,
            2 => 8,
            3 => own - 1,
            4 => own - 4,
            5 => own + 8,
            6 => usize::MAX,
            7 => self.below(own.min(256)),
            8 => own / 2,
            _ => own,
        }
    }
    /// A pointer to `v`, or sometimes NULL.
    fn ptr<T>(&mut self, v: &T) -> *const T {
        if self.chance(24) {
            std::ptr::null()
        } else {
            v
        }
    }
}

/// A checkpoint's header (magic, version, length, checksum) and its description's bytes
/// (`src/sim/checkpoint.rs`).
const CKP_HEADER: usize = 28;
const CKP_DESC: usize = 179;

/// FNV-1a 64, the checkpoint's checksum.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, &b| {
        (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// A simulation the run holds, with what it knows of it.
struct Slot {
    sim: *mut SpumeSim,
    host: bool,
    /// The numerical guard is on and the state was finite when it was turned on: values stay finite.
    guard: bool,
    /// max_water_particles when known (from the desc), for counts just above it.
    cap: Option<usize>,
    info: SpumeSimInfo,
    solids: Vec<u32>,
    emitters: Vec<u32>,
    fields: Vec<u32>,
    kills: Vec<u32>,
    /// The next host water id, and the last frame's count (reused ids carry L).
    host_next_id: u64,
    host_last: (u64, usize),
}

/// What a refused call must leave as it was.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Snap {
    hash: u64,
    generation: u64,
    stats: [u64; 12],
}

static LOG_CALLS: AtomicU64 = AtomicU64::new(0);
static LOG_BAD: AtomicU64 = AtomicU64::new(0);

unsafe extern "C" fn log_cb(user: *mut c_void, level: u32, message: *const c_char) {
    LOG_CALLS.fetch_add(1, Ordering::Relaxed);
    let ok = !message.is_null()
        && (level == SPUME_LOG_ERROR || level == SPUME_LOG_WARNING)
        && user as usize == 0x5eed
        && unsafe { CStr::from_ptr(message) }.to_str().is_ok();
    if !ok {
        LOG_BAD.fetch_add(1, Ordering::Relaxed);
    }
}

const PRESETS: [(&str, &str); 7] = [
    ("dam-break", include_str!("../../scenes/dam-break.toml")),
    ("db128", include_str!("../../scenes/db128.toml")),
    (
        "rotating-emitter",
        include_str!("../../scenes/rotating-emitter.toml"),
    ),
    ("still-tank", include_str!("../../scenes/still-tank.toml")),
    ("tornado", include_str!("../../scenes/tornado.toml")),
    ("two-boxes", include_str!("../../scenes/two-boxes.toml")),
    ("u-corridor", include_str!("../../scenes/u-corridor.toml")),
];
const OBJ: &str = include_str!("../../scenes/u_corridor.obj");

/// Tokens a mutation puts in place of a number.
const NUMBERS: [&str; 24] = [
    "0",
    "-1",
    "1",
    "2",
    "3",
    "0.0",
    "-0.0",
    "nan",
    "inf",
    "-inf",
    "1e30",
    "-1e30",
    "1e-30",
    "4294967296",
    "4294967295",
    "18446744073709551616",
    "9999999",
    "65537",
    "0.5",
    "1e9",
    "\"x\"",
    "[]",
    "true",
    "-9223372036854775808",
];

/// Lines a mutation inserts.
const LINES: [&str; 23] = [
    "[sim]",
    "[foam]",
    "[camera]",
    "[[water]]",
    "[[solid]]",
    "[[emitter]]",
    "[[force]]",
    "[[kill_box]]",
    "[size.tiny]",
    "type = \"mesh\"",
    "type = \"sphere\"",
    "path = \"u_corridor.obj\"",
    "path = \"/dev/null\"",
    "path = \"/dev/zero\"",
    "path = \"missing.obj\"",
    "min = [0.1, 0.1, 0.1]",
    "max = [0.0, 0.0, 0.0]",
    "keys = [{ time = 0 }, { time = 0 }]",
    "spin = { axis = [0, 0, 0], degrees_per_second = 1e30 }",
    "view = [1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0]",
    "resolution = 1",
    "\u{0}\u{feff}\u{1f30a} = \"\\u0000\"",
    "a.b.c = 1",
];

fn scene_dir() -> std::path::PathBuf {
    // One per thread: the tests of a binary run side by side, and a checkpoint one writes must
    // not be the one another loads.
    let thread: String = format!("{:?}", std::thread::current().id())
        .chars()
        .filter(char::is_ascii_digit)
        .collect();
    let d = std::env::temp_dir().join(format!("spume-fuzz-{}-{thread}", std::process::id()));
    if !d.join("u_corridor.obj").exists() {
        std::fs::create_dir_all(&d).expect("temp dir");
        std::fs::write(d.join("u_corridor.obj"), OBJ).expect("obj");
    }
    d
}

/// A preset's text, mutated: numbers replaced, lines dropped, doubled or inserted, bytes flipped.
fn mutated_scene(b: &mut Bytes) -> Vec<u8> {
    let (_, text) = PRESETS[b.below(PRESETS.len())];
    // Keep the budgets small so that a mutated rate or spawn rate cannot make a case slow.
    let mut text = text.replacen(
        "[sim]\n",
        "[sim]\nmax_water_particles = 10000\nworker_count = 1\n",
        1,
    );
    if let Some(i) = text.find("[foam]\n") {
        text.insert_str(i + 7, "max_foam_particles = 5000\n");
    } else {
        text.push_str("\n[foam]\nmax_foam_particles = 5000\n");
    }
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let n = b.below(6);
    for _ in 0..n {
        if lines.is_empty() {
            break;
        }
        let i = b.below(256) * lines.len() / 256;
        match b.below(6) {
            0 | 1 => {
                // Replace the k-th number of the line.
                let line = &lines[i];
                let spans = number_spans(line);
                if !spans.is_empty() {
                    let (s, e) = spans[b.below(spans.len())];
                    let tok = NUMBERS[b.below(NUMBERS.len())];
                    lines[i] = format!("{}{}{}", &line[..s], tok, &line[e..]);
                }
            }
            2 => {
                lines.remove(i);
            }
            3 => {
                let l = lines[i].clone();
                lines.insert(i, l);
            }
            4 => lines.insert(i, LINES[b.below(LINES.len())].to_string()),
            _ => {
                let l = &mut lines[i];
                // At a character boundary: `LINES` holds multi-byte characters.
                let mut cut = b.below(256) * (l.len() + 1) / 256;
                while !l.is_char_boundary(cut) {
                    cut -= 1;
                }
                l.truncate(cut);
            }
        }
    }
    let mut out = lines.join("\n").into_bytes();
    if b.chance(16) && !out.is_empty() {
        let i = b.below(256) * out.len() / 256;
        out[i] ^= b.byte() | 1;
    }
    out
}

/// Byte ranges of the numbers in a line (digits, sign, dot, exponent).
fn number_spans(line: &str) -> Vec<(usize, usize)> {
    let bytes = line.as_bytes();
    let mut spans = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        let starts = c.is_ascii_digit()
            || (c == b'-' && i + 1 < bytes.len() && bytes[i + 1].is_ascii_digit());
        if starts && (i == 0 || !bytes[i - 1].is_ascii_alphanumeric() && bytes[i - 1] != b'_') {
            let s = i;
            i += 1;
            while i < bytes.len()
                && (bytes[i].is_ascii_digit()
                    || matches!(bytes[i], b'.' | b'e' | b'E' | b'_')
                    || (matches!(bytes[i], b'-' | b'+') && matches!(bytes[i - 1], b'e' | b'E')))
            {
                i += 1;
            }
            spans.push((s, i));
        } else {
            i += 1;
        }
    }
    spans
}

fn identity() -> [f32; 16] {
    let mut m = [0f32; 16];
    m[0] = 1.0;
    m[5] = 1.0;
    m[10] = 1.0;
    m[15] = 1.0;
    m
}

/// A rigid transform (a turn about y and a shift), sometimes broken (scaled, NaN, garbage).
fn matrix(b: &mut Bytes) -> [f32; 16] {
    let mut m = identity();
    let a = b.byte() as f32 * 0.05;
    let (s, c) = a.sin_cos();
    m[0] = c;
    m[2] = -s;
    m[8] = s;
    m[10] = c;
    m[12] = b.frac() * 0.5 - 0.1;
    m[13] = b.frac() * 0.3;
    m[14] = b.frac() * 0.5 - 0.1;
    let breaks = if b.chance(3) { 1 + b.below(3) } else { 0 };
    for _ in 0..breaks {
        match b.below(4) {
            0 => m[b.below(16)] = b.f32(),
            1 => m[b.below(3) * 5] *= 2.0,
            2 => m[15] = 0.0,
            _ => m = [b.f32(); 16],
        }
    }
    m
}

/// A matrix and its layout (SPUME_MATRIX_LAYOUT_TRANSPOSED gets the transposed matrix, so
/// that it stays the same transform), sometimes an unknown layout.
fn laid_out(b: &mut Bytes) -> ([f32; 16], u32) {
    let mut m = matrix(b);
    let layout = b.enum_u32(2);
    if layout == SPUME_MATRIX_LAYOUT_TRANSPOSED {
        let t = m;
        for r in 0..4 {
            for c in 0..4 {
                m[4 * r + c] = t[4 * c + r];
            }
        }
    }
    (m, layout)
}

fn status_ok(st: SpumeStatus, what: &str) {
    assert!(
        st <= SPUME_ERR_NUMERICAL && st != SPUME_ERR_PANICKED && st != SPUME_ERR_POISONED,
        "{what}: status {st} ({:?})",
        // SAFETY: spume_status_name returns a static NUL-terminated string.
        unsafe { CStr::from_ptr(spume_status_name(st)) }
    );
}

fn last_error(sim: *const SpumeSim) -> String {
    let mut buf = [0 as c_char; 1024];
    // SAFETY: buf holds 1024 bytes.
    let need = unsafe { spume_last_error(sim, buf.as_mut_ptr(), buf.len()) };
    assert!(need >= 1, "spume_last_error returned 0");
    // SAFETY: NUL-terminated by spume_last_error.
    unsafe { CStr::from_ptr(buf.as_ptr()) }
        .to_string_lossy()
        .into_owned()
}

fn stats(sim: *const SpumeSim) -> SpumeStats {
    let mut st = SpumeStats {
        struct_size: size_of::<SpumeStats>(),
        ..Default::default()
    };
    // SAFETY: a live handle and a full-size stats struct.
    assert_eq!(unsafe { spume_sim_get_stats(sim, &mut st) }, SPUME_OK);
    st
}

fn snap(sim: *const SpumeSim) -> Snap {
    let mut hash = 0u64;
    // SAFETY: a live handle.
    let st = unsafe { spume_sim_state_hash(sim, &mut hash) };
    assert_eq!(st, SPUME_OK, "state hash: {}", last_error(sim));
    let s = stats(sim);
    // SAFETY: SpumeFoamBuffer is plain data; the library fills it.
    let mut fb: SpumeFoamBuffer = unsafe { std::mem::zeroed() };
    // SAFETY: a live handle.
    assert_eq!(unsafe { spume_sim_get_foam_buffer(sim, &mut fb) }, SPUME_OK);
    Snap {
        hash,
        generation: fb.generation,
        stats: [
            s.step,
            s.time.to_bits(),
            s.water_count as u64,
            s.foam_count as u64,
            s.foam_spawned as u64,
            s.substeps as u64,
            s.cfl.to_bits() as u64,
            s.pressure_iterations as u64,
            s.max_speed.to_bits() as u64,
            s.ms_total.to_bits() as u64,
            s.water_emitted as u64,
            s.foam_refused as u64,
        ],
    }
}

/// Water particles above which a simulation leaves the run: a mutated scene may lift the budget
/// and particles_per_cell, and millions of particles are valid but take seconds a step.
const MAX_WATER: usize = 200_000;

/// Whether every water and foam value of `sim` is finite (positions, velocities, spins, lifetimes).
fn state_is_finite(sim: *mut SpumeSim) -> bool {
    // SAFETY: plain data filled by the library.
    let mut w: SpumeWaterBuffer = unsafe { std::mem::zeroed() };
    let mut f: SpumeFoamBuffer = unsafe { std::mem::zeroed() };
    // SAFETY: a live handle.
    let ok = unsafe { spume_sim_get_water_buffer(sim, &mut w) == SPUME_OK }
        && unsafe { spume_sim_get_foam_buffer(sim, &mut f) == SPUME_OK };
    assert!(ok, "buffers of a live handle");
    let all = |p: *const f32, n: usize| {
        // SAFETY: a view of n floats (or NULL when there are none).
        p.is_null()
            || unsafe { std::slice::from_raw_parts(p, n) }
                .iter()
                .all(|c| c.is_finite())
    };
    let (n, m) = (w.count, f.count);
    all(w.positions, 3 * n)
        && all(w.velocities, 3 * n)
        && all(w.angular_velocities, 3 * n)
        && all(f.positions, 3 * m)
        && all(f.velocities, 3 * m)
        && all(f.lifetimes, m)
}

/// The buffers agree with their counts and with each other.
fn check_buffers(slot: &Slot) {
    let sim = slot.sim;
    // SAFETY: plain data filled by the library.
    let mut w: SpumeWaterBuffer = unsafe { std::mem::zeroed() };
    // SAFETY: a live handle.
    assert_eq!(unsafe { spume_sim_get_water_buffer(sim, &mut w) }, SPUME_OK);
    let n = w.count;
    if n == 0 {
        assert!(w.positions.is_null() && w.velocities.is_null() && w.ids.is_null());
        assert!(w.angular_velocities.is_null());
    } else {
        assert!(!w.positions.is_null() && !w.velocities.is_null() && !w.ids.is_null());
        // SAFETY: the view holds count entries per array.
        let (x, v, ids) = unsafe {
            (
                std::slice::from_raw_parts(w.positions, 3 * n),
                std::slice::from_raw_parts(w.velocities, 3 * n),
                std::slice::from_raw_parts(w.ids, n),
            )
        };
        if slot.guard {
            assert!(x.iter().chain(v).all(|c| c.is_finite()), "non-finite water");
        }
        let mut sorted = ids.to_vec();
        sorted.sort_unstable();
        assert!(sorted.windows(2).all(|p| p[0] != p[1]), "repeated water id");
        if !w.angular_velocities.is_null() {
            // SAFETY: count entries.
            let om = unsafe { std::slice::from_raw_parts(w.angular_velocities, 3 * n) };
            if slot.guard {
                assert!(om.iter().all(|c| c.is_finite()), "non-finite omega");
            }
        }
    }
    // SAFETY: plain data filled by the library.
    let mut f: SpumeFoamBuffer = unsafe { std::mem::zeroed() };
    // SAFETY: a live handle.
    assert_eq!(unsafe { spume_sim_get_foam_buffer(sim, &mut f) }, SPUME_OK);
    let m = f.count;
    assert_eq!(
        m,
        stats(sim).foam_count as usize,
        "foam count differs from the stats"
    );
    let mut copy = vec![SpumeFoamParticle::default(); m];
    let mut got = usize::MAX;
    // SAFETY: copy holds m records.
    let st = unsafe { spume_sim_copy_foam(sim, copy.as_mut_ptr(), m, &mut got) };
    assert_eq!((st, got), (SPUME_OK, m), "copy_foam");
    if m == 0 {
        assert!(f.positions.is_null() && f.velocities.is_null() && f.lifetimes.is_null());
        assert!(f.kinds.is_null() && f.angular_speeds.is_null() && f.ids.is_null());
        return;
    }
    // SAFETY: the view holds count entries per array.
    let (x, v, life, kind, ang, ids) = unsafe {
        (
            std::slice::from_raw_parts(f.positions, 3 * m),
            std::slice::from_raw_parts(f.velocities, 3 * m),
            std::slice::from_raw_parts(f.lifetimes, m),
            std::slice::from_raw_parts(f.kinds, m),
            std::slice::from_raw_parts(f.angular_speeds, m),
            std::slice::from_raw_parts(f.ids, m),
        )
    };
    for i in 0..m {
        let r = &copy[i];
        assert!(kind[i] <= SPUME_FOAM_KIND_BUBBLE, "foam kind {}", kind[i]);
        assert_eq!(r.kind, kind[i]);
        assert_eq!(r.id, ids[i]);
        assert_eq!(r.reserved, 0);
        for a in 0..3 {
            assert_eq!(r.position[a].to_bits(), x[3 * i + a].to_bits());
            assert_eq!(r.velocity[a].to_bits(), v[3 * i + a].to_bits());
        }
        assert_eq!(r.lifetime.to_bits(), life[i].to_bits());
        assert_eq!(r.angular_speed.to_bits(), ang[i].to_bits());
        if slot.guard {
            assert!(
                x[3 * i..3 * i + 3]
                    .iter()
                    .chain(&v[3 * i..3 * i + 3])
                    .all(|c| c.is_finite())
                    && life[i].is_finite(),
                "non-finite foam particle {i}"
            );
        }
    }
    let mut sorted = ids.to_vec();
    sorted.sort_unstable();
    assert!(sorted.windows(2).all(|p| p[0] != p[1]), "repeated foam id");
}

struct Run {
    /// SPUME_FUZZ_TRACE=1: print every call, its status and time (to find a slow or failing call).
    trace: bool,
    last: std::time::Instant,
    /// A large mesh was added (see `add_mesh`).
    big_mesh: bool,
    slots: Vec<Slot>,
    tally: Tally,
    scene_dir: Option<std::path::PathBuf>,
}

impl Run {
    /// Checks a status and, for a refused call on a live simulation, that nothing changed.
    fn check(
        &mut self,
        what: &'static str,
        st: SpumeStatus,
        sim: *mut SpumeSim,
        before: Option<Snap>,
    ) {
        let e = self.tally.by_call.entry(what).or_default();
        e.0 += 1;
        e.1 += (st == SPUME_OK) as u64;
        if self.trace {
            eprintln!(
                "{:4} {what} -> {st} ({:.1} ms)",
                self.tally.calls,
                self.last.elapsed().as_secs_f64() * 1e3
            );
            self.last = std::time::Instant::now();
        }
        self.tally.calls += 1;
        self.tally.by_status[(st as usize).min(11)] += 1;
        status_ok(st, what);
        if st == SPUME_OK {
            self.tally.ok += 1;
            return;
        }
        let msg = last_error(sim);
        assert!(!msg.is_empty(), "{what}: status {st} without a message");
        if self.trace {
            eprintln!("       {msg}");
        }
        if let Some(b) = before {
            let after = snap(sim);
            assert_eq!(
                b, after,
                "{what} was refused (status {st}: {msg}) but changed the simulation"
            );
        }
    }

    /// A read-only call: it must change nothing whatever it returns.
    fn check_read(
        &mut self,
        what: &'static str,
        st: SpumeStatus,
        sim: *mut SpumeSim,
        before: Snap,
    ) {
        self.check(what, st, sim, Some(before));
        assert_eq!(before, snap(sim), "{what} (a read) changed the simulation");
    }

    fn pick(&self, b: &mut Bytes) -> Option<usize> {
        let k = b.byte();
        if self.slots.is_empty() || k < 12 {
            None
        } else {
            Some(k as usize % self.slots.len())
        }
    }

    /// Mostly a simulation that has objects of the kind an edit names.
    fn pick_for(&self, b: &mut Bytes, f: fn(&Slot) -> &Vec<u32>) -> Option<usize> {
        let i = self.pick(b);
        if b.chance(4) || i.is_some_and(|i| !f(&self.slots[i]).is_empty()) {
            return i;
        }
        self.slots.iter().position(|s| !f(s).is_empty()).or(i)
    }

    fn add_slot(&mut self, sim: *mut SpumeSim, host: bool, cap: Option<usize>) {
        let mut info = SpumeSimInfo {
            struct_size: size_of::<SpumeSimInfo>(),
            ..Default::default()
        };
        // SAFETY: a live handle and a full-size info struct.
        assert_eq!(unsafe { spume_sim_get_info(sim, &mut info) }, SPUME_OK);
        assert!(info.resolution.iter().all(|&r| r >= 2));
        assert!(info.cell_size > 0.0 && info.cell_size.is_finite());
        self.tally.created += 1;
        self.slots.push(Slot {
            sim,
            host,
            guard: true,
            cap,
            info,
            solids: Vec::new(),
            emitters: Vec::new(),
            fields: Vec::new(),
            kills: Vec::new(),
            host_next_id: 1,
            host_last: (1, 0),
        });
    }

    fn create(&mut self, b: &mut Bytes) {
        // SAFETY: plain data, filled by spume_sim_desc_init below.
        let mut d: SpumeSimDesc = unsafe { std::mem::zeroed() };
        let init_abi = if b.chance(32) {
            b.u32()
        } else {
            SPUME_ABI_VERSION
        };
        let init_size = if b.chance(32) {
            b.struct_size(size_of::<SpumeSimDesc>())
        } else {
            size_of::<SpumeSimDesc>()
        };
        // SAFETY: d is a full-size desc; init writes at most its size.
        let st = unsafe { spume_sim_desc_init(&mut d, init_abi, init_size) };
        self.check("spume_sim_desc_init", st, std::ptr::null_mut(), None);
        if st != SPUME_OK {
            // SAFETY: a full-size desc.
            let st = unsafe {
                spume_sim_desc_init(&mut d, SPUME_ABI_VERSION, size_of::<SpumeSimDesc>())
            };
            assert_eq!(st, SPUME_OK);
        }
        // Tiny grids: 8^3 .. 16 x 8 x 8 cells, small budgets, one worker.
        match b.below(3) {
            0 => d.domain_max = [0.5, 0.5, 0.5],
            1 => d.domain_max = [0.5, 0.25, 0.25],
            _ => d.domain_max = [0.25, 0.25, 0.25],
        }
        d.cell_size = if b.chance(2) { 1.0 / 16.0 } else { 1.0 / 32.0 };
        d.worker_count = 1;
        d.max_water_particles = 5_000;
        d.max_foam_particles = 5_000;
        d.max_pressure_iterations = 200;
        if b.chance(3) {
            d.compare_baseline = 1;
        }
        if b.chance(3) {
            d.metrics = 1;
        }
        if b.chance(4) {
            d.water_source = SPUME_WATER_SOURCE_HOST;
        }
        if b.chance(3) {
            d.log_callback = Some(log_cb);
            d.log_user_data = 0x5eed as *mut c_void;
        }
        for _ in 0..b.below(4) {
            self.mutate_desc(b, &mut d);
        }
        // Grids up to 64 M cells are valid but take seconds a step: keep accepted grids tiny
        // (refused sizes, too small or above the limit, stay as they are), the cell size too (a
        // domain set back with a mutated cell of 1 mm was 31 M cells: input hang-81703e62ddd2ef9a).
        let cells: f64 = (0..3)
            .map(|a| {
                ((d.domain_max[a] as f64 - d.domain_min[a] as f64) / d.cell_size as f64).ceil()
            })
            .product();
        if cells > 20_000.0 && cells <= (64u64 << 20) as f64 {
            d.domain_min = [0.0; 3];
            d.domain_max = [0.5, 0.25, 0.25];
            d.cell_size = 1.0 / 32.0;
        }
        // Budgets up to u32::MAX are valid, and with a hostile spawn or emitter rate a sim fills
        // them: at ~100 B a particle that is hundreds of GB asked for. Keep accepted budgets small.
        d.max_water_particles = d.max_water_particles.min(100_000);
        d.max_foam_particles = d.max_foam_particles.min(100_000);
        if self.trace {
            eprintln!(
                "       desc: domain {:?}..{:?} cell {} workers {} substeps {} ppc {} pressure its {} \
                 curvature its {} water {} foam {} spacing {} support {} baseline {} metrics {} source {}",
                d.domain_min, d.domain_max, d.cell_size, d.worker_count, d.max_substeps,
                d.particles_per_cell, d.max_pressure_iterations, d.curvature_iterations,
                d.max_water_particles, d.max_foam_particles, d.projective_spacing,
                d.angular_support, d.compare_baseline, d.metrics, d.water_source
            );
        }
        let mut out: *mut SpumeSim = 0x1 as *mut SpumeSim;
        let desc_ptr = b.ptr(&d);
        let null_out = b.chance(48);
        // SAFETY: desc_ptr is NULL or a full-size desc; out is writable.
        let st = unsafe {
            spume_sim_create(
                desc_ptr,
                if null_out {
                    std::ptr::null_mut()
                } else {
                    &mut out
                },
            )
        };
        self.check("spume_sim_create", st, std::ptr::null_mut(), None);
        if null_out {
            assert_ne!(st, SPUME_OK);
            return;
        }
        if st == SPUME_OK {
            assert!(!out.is_null() && out as usize != 1);
            let cap = Some(d.max_water_particles as usize);
            self.add_slot(out, d.water_source == SPUME_WATER_SOURCE_HOST, cap);
        } else {
            assert!(out.is_null(), "failed create left *out_sim set");
        }
    }

    fn mutate_desc(&mut self, b: &mut Bytes, d: &mut SpumeSimDesc) {
        match b.below(48) {
            0 => d.struct_size = b.struct_size(size_of::<SpumeSimDesc>()),
            1 => d.abi_version = b.u32(),
            2 => d.domain_min[b.below(3)] = b.f32(),
            3 => d.domain_max[b.below(3)] = b.f32(),
            4 => d.cell_size = b.f32(),
            5 => d.gravity[b.below(3)] = b.f32(),
            6 => d.worker_count = [0, 2, 3, 1025, u32::MAX][b.below(5)],
            7 => d.seed = b.raw_u64(),
            8 => d.max_water_particles = b.u32().min(if b.chance(2) { 100 } else { u32::MAX }),
            9 => d.max_foam_particles = b.u32().min(if b.chance(2) { 100 } else { u32::MAX }),
            // Up to 1000 substeps is valid but slow (seconds a step under AddressSanitizer).
            10 => {
                let v = b.u32();
                d.max_substeps = if (17..=1000).contains(&v) { 16 } else { v };
            }
            11 => d.max_cfl = b.f32(),
            12 => d.max_dt = b.f32(),
            13 => d.flip_ratio = b.f32(),
            14 => d.transfer = b.enum_u32(2),
            15 => d.particles_per_cell = b.u32(),
            16 => d.density = b.f32(),
            17 => d.pressure_tolerance = b.f32(),
            18 => d.max_pressure_iterations = b.u32().min(2000),
            19 => d.reseed = b.enum_u32(2),
            20 => d.particle_separation = b.f32(),
            21 => d.angular_momentum = b.enum_u32(2),
            22 => d.alpha = b.f32(),
            23 => d.beta = b.f32(),
            24 => d.gamma = b.f32(),
            25 => d.inertia_k = b.f32(),
            26 => d.projective_spacing = b.f32(),
            27 => {
                d.log_callback = None;
                d.log_user_data = std::ptr::null_mut();
            }
            28 => d.curvature_iterations = b.u32(),
            29 => d.spawn_rate = b.f32(),
            30 => d.weber_min = b.f32(),
            31 => d.weber_max = b.f32(),
            32 => d.foam_lifetime = b.f32(),
            33 => d.momentum_gain = b.f32(),
            34 => d.max_screen_density = b.u32(),
            35 => d.spray_drag = b.f32(),
            36 => d.bubble_buoyancy = b.f32(),
            37 => d.bubble_drag = b.f32(),
            38 => d.cohesion = b.f32(),
            39 => d.angular_support = b.f32(),
            40 => d.angular_velocity_limit = b.f32(),
            41 => d.compare_baseline = b.enum_u32(2),
            42 => d.metrics = b.enum_u32(2),
            43 => d.water_source = b.enum_u32(2),
            44 => d.domain_max = [b.f32(); 3],
            45 => d.domain_min = [b.f32(); 3],
            46 => d.cell_size = [0.2, 0.3, 1.0 / 8.0, 0.01][b.below(4)],
            _ => {
                // Every float field at once, as garbage.
                d.max_cfl = b.f32();
                d.flip_ratio = b.f32();
                d.alpha = b.f32();
            }
        }
    }

    fn create_from_scene(&mut self, b: &mut Bytes) {
        let dir = self.scene_dir.get_or_insert_with(scene_dir).clone();
        let text = mutated_scene(b);
        let path = dir.join("scene.toml");
        std::fs::write(&path, &text).expect("write scene");
        let cpath = match b.below(32) {
            0 => None,
            1 => Some(CString::new(dir.join("missing.toml").to_str().unwrap()).unwrap()),
            2 => Some(CString::new(dir.to_str().unwrap()).unwrap()),
            3 => Some(CString::new(vec![0xffu8, 0xfe, b'x']).unwrap()),
            4 => Some(CString::new("").unwrap()),
            5 => Some(CString::new("/dev/zero").unwrap()),
            _ => Some(CString::new(path.to_str().unwrap()).unwrap()),
        };
        let size = match b.below(16) {
            0 => None,
            1 => Some(CString::new("paper-but-missing").unwrap()),
            2 => Some(CString::new(vec![0xc3u8, 0x28]).unwrap()),
            3 => Some(CString::new("").unwrap()),
            _ => Some(CString::new("tiny").unwrap()),
        };
        let mut out: *mut SpumeSim = 0x1 as *mut SpumeSim;
        // SAFETY: NUL-terminated strings or NULL; out is writable.
        let st = unsafe {
            spume_sim_create_from_scene_file(
                cpath.as_ref().map_or(std::ptr::null(), |c| c.as_ptr()),
                size.as_ref().map_or(std::ptr::null(), |c| c.as_ptr()),
                &mut out,
            )
        };
        self.check(
            "spume_sim_create_from_scene_file",
            st,
            std::ptr::null_mut(),
            None,
        );
        if st == SPUME_OK {
            assert!(!out.is_null() && out as usize != 1);
            // The base size of a preset is preview-sized: keep the run fast.
            if size.is_none() || stats(out).water_count as usize > MAX_WATER {
                // SAFETY: a live handle.
                unsafe { spume_sim_destroy(out) };
                return;
            }
            self.add_slot(out, false, None);
        } else {
            assert!(out.is_null(), "failed create left *out_sim set");
        }
    }

    fn destroy(&mut self, b: &mut Bytes) {
        match self.pick(b) {
            // SAFETY: NULL is documented as fine.
            None => unsafe { spume_sim_destroy(std::ptr::null_mut()) },
            Some(i) => {
                let s = self.slots.remove(i);
                // SAFETY: a live handle, destroyed once.
                unsafe { spume_sim_destroy(s.sim) };
            }
        }
    }

    fn known(&self, i: Option<usize>, f: fn(&Slot) -> &Vec<u32>) -> Vec<u32> {
        i.map_or(Vec::new(), |i| f(&self.slots[i]).clone())
    }

    fn sim_of(&self, i: Option<usize>) -> *mut SpumeSim {
        i.map_or(std::ptr::null_mut(), |i| self.slots[i].sim)
    }

    fn before(&self, i: Option<usize>) -> Option<Snap> {
        i.map(|i| snap(self.slots[i].sim))
    }

    fn id(&self, b: &mut Bytes, known: &[u32]) -> u32 {
        match b.below(12) {
            0 => 0,
            1 => b.u32(),
            2 => known.iter().max().copied().unwrap_or(0).wrapping_add(1),
            _ if !known.is_empty() => known[b.below(known.len().min(256))],
            _ => b.below(8) as u32,
        }
    }

    /// A point of the slot's domain (mostly inside).
    fn point(&self, b: &mut Bytes, i: Option<usize>) -> [f32; 3] {
        let (lo, hi) = i.map_or(([0.0; 3], [0.5; 3]), |i| {
            (self.slots[i].info.domain_min, self.slots[i].info.domain_max)
        });
        if b.chance(16) {
            return [b.f32(), b.f32(), b.f32()];
        }
        let mut p = [0f32; 3];
        for a in 0..3 {
            p[a] = lo[a] + b.frac() * (hi[a] - lo[a]);
        }
        p
    }

    /// Two points as a box: mostly sorted (lower corner first), sometimes as they came.
    fn boxed(&self, b: &mut Bytes, i: Option<usize>) -> ([f32; 3], [f32; 3]) {
        let (p, q) = (self.point(b, i), self.point(b, i));
        if b.chance(4) {
            (p, q)
        } else {
            (
                [0, 1, 2].map(|a| p[a].min(q[a])),
                [0, 1, 2].map(|a| p[a].max(q[a])),
            )
        }
    }

    fn step(&mut self, b: &mut Bytes) {
        let i = self.pick(b);
        let dt = match b.below(8) {
            0 => b.f32(),
            1 => 1.0 / 60.0,
            2 => 1.0 / 240.0,
            3 => 0.1,
            4 => 0.10000001,
            _ => 1.0 / 120.0,
        };
        let sim = self.sim_of(i);
        let before = self.before(i);
        // SAFETY: a live handle or NULL.
        let st = unsafe { spume_sim_step(sim, dt) };
        self.check("spume_sim_step", st, sim, before);
        if st == SPUME_OK {
            self.tally.steps += 1;
        }
        if let (SPUME_OK, Some(i)) = (st, i) {
            self.retire_if_huge(i);
        }
    }

    /// Destroys slot `i` if it holds more than `MAX_WATER` particles (the reseeding or a fluid
    /// box can fill millions).
    fn retire_if_huge(&mut self, i: usize) {
        if stats(self.slots[i].sim).water_count as usize > MAX_WATER {
            let s = self.slots.remove(i);
            // SAFETY: a live handle, destroyed once.
            unsafe { spume_sim_destroy(s.sim) };
        }
    }

    fn camera(&mut self, b: &mut Bytes) {
        let i = self.pick(b);
        let sim = self.sim_of(i);
        // SAFETY: plain data, filled by spume_camera_desc_init.
        let mut c: SpumeCameraDesc = unsafe { std::mem::zeroed() };
        // SAFETY: a full-size desc.
        let st = unsafe {
            spume_camera_desc_init(&mut c, SPUME_ABI_VERSION, size_of::<SpumeCameraDesc>())
        };
        assert_eq!(st, SPUME_OK);
        let (lo, hi) = i.map_or(([0.0; 3], [0.5; 3]), |i| {
            (self.slots[i].info.domain_min, self.slots[i].info.domain_max)
        });
        let mid = [0, 1, 2].map(|a| 0.5 * (lo[a] + hi[a]));
        let eye = [mid[0], hi[1] + 0.3, hi[2] + 1.0];
        let up = [0.0f32, 1.0, 0.0];
        let (w, h) = match b.below(8) {
            0 => (b.u32(), b.u32()),
            1 => (1, 1),
            2 => (120, 90),
            _ => (64, 48),
        };
        // SAFETY: a full-size desc and three points.
        let st = unsafe {
            spume_camera_look_at(
                &mut c,
                eye.as_ptr(),
                mid.as_ptr(),
                up.as_ptr(),
                0.9,
                0.05,
                20.0,
                w,
                h,
            )
        };
        self.check("spume_camera_look_at", st, std::ptr::null_mut(), None);
        for _ in 0..b.below(4) {
            match b.below(9) {
                0 => c.view[b.below(16)] = b.f32(),
                1 => c.projection[b.below(16)] = b.f32(),
                2 => c.matrix_layout = b.enum_u32(2),
                3 => c.clip_depth = b.enum_u32(3),
                4 => c.flags = b.enum_u32(2),
                5 => c.viewport_width = b.u32(),
                6 => c.struct_size = b.struct_size(size_of::<SpumeCameraDesc>()),
                7 => {
                    // Singular: a zero row, or the whole matrix zero.
                    let r = b.below(4);
                    for k in 0..4 {
                        c.projection[r + 4 * k] = 0.0;
                    }
                }
                _ => {
                    // Orthographic.
                    c.projection = identity();
                    c.projection[10] = -0.1;
                }
            }
        }
        // Viewports up to 64 M pixels are valid but make big screen maps: keep accepted ones small.
        let (vw, vh) = (c.viewport_width as u64, c.viewport_height as u64);
        if (1..=65536).contains(&vw) && (1..=65536).contains(&vh) && vw * vh > 1 << 18 {
            (c.viewport_width, c.viewport_height) = (64, 48);
        }
        let before = self.before(i);
        let cp = b.ptr(&c);
        // SAFETY: a live handle or NULL; cp NULL or a full-size desc.
        let st = unsafe { spume_sim_set_projection_matrix(sim, cp) };
        self.check("spume_sim_set_projection_matrix", st, sim, before);
        // The same desc through the handle-free camera calls.
        let world = self.point(b, i);
        let mut out = [0f32; 3];
        // SAFETY: cp NULL or a full desc; world and out hold 3 floats.
        let st = unsafe { spume_camera_project(cp, b.ptr(&world) as *const f32, out.as_mut_ptr()) };
        self.check("spume_camera_project", st, std::ptr::null_mut(), None);
        let screen = [b.f32(), 20.0, b.frac() * 5.0];
        // SAFETY: as above.
        let st = unsafe { spume_camera_unproject(cp, screen.as_ptr(), out.as_mut_ptr()) };
        self.check("spume_camera_unproject", st, std::ptr::null_mut(), None);
        // look_at with hostile numbers.
        let (e2, t2) = (self.point(b, i), self.point(b, i));
        let up2 = [b.f32(), b.f32(), b.f32()];
        // SAFETY: a full-size desc (or NULL) and three points (or NULL).
        let st = unsafe {
            spume_camera_look_at(
                if b.chance(16) {
                    std::ptr::null_mut()
                } else {
                    &mut c
                },
                b.ptr(&e2) as *const f32,
                t2.as_ptr(),
                up2.as_ptr(),
                b.f32(),
                b.f32(),
                b.f32(),
                b.u32(),
                b.u32(),
            )
        };
        self.check("spume_camera_look_at", st, std::ptr::null_mut(), None);
    }

    fn scene_edit(&mut self, b: &mut Bytes) {
        let op = b.below(16);
        let i = match op {
            5 | 6 => self.pick_for(b, |s| &s.solids),
            9 => self.pick_for(b, |s| &s.emitters),
            11 => self.pick_for(b, |s| &s.kills),
            12..=14 => self.pick_for(b, |s| &s.fields),
            _ => self.pick(b),
        };
        let sim = self.sim_of(i);
        let before = self.before(i);
        match op {
            0 | 1 => {
                let (lo, hi, v) = (self.point(b, i), self.point(b, i), [b.frac(), 0.0, b.f32()]);
                let (lo, hi) = if b.chance(4) {
                    (lo, hi)
                } else {
                    (
                        [0, 1, 2].map(|a| lo[a].min(hi[a])),
                        [0, 1, 2].map(|a| lo[a].max(hi[a])),
                    )
                };
                // SAFETY: NULL or 3 floats each.
                let st = unsafe {
                    spume_sim_add_fluid_box(
                        sim,
                        b.ptr(&lo) as *const f32,
                        b.ptr(&hi) as *const f32,
                        b.ptr(&v) as *const f32,
                    )
                };
                self.check("spume_sim_add_fluid_box", st, sim, before);
                if st == SPUME_OK {
                    self.retire_if_huge(i.unwrap());
                }
            }
            2 => {
                let (lo, hi) = self.boxed(b, i);
                let mut id = 0u32;
                // SAFETY: NULL or 3 floats each; id writable or NULL.
                let st = unsafe {
                    spume_sim_add_solid_box(
                        sim,
                        b.ptr(&lo) as *const f32,
                        hi.as_ptr(),
                        if b.chance(8) {
                            std::ptr::null_mut()
                        } else {
                            &mut id
                        },
                    )
                };
                self.check("spume_sim_add_solid_box", st, sim, before);
                if st == SPUME_OK && id != 0 {
                    self.slots[i.unwrap()].solids.push(id);
                }
            }
            3 => {
                let c = self.point(b, i);
                let r = if b.chance(2) { 0.05 } else { b.f32() };
                let mut id = 0u32;
                // SAFETY: as above.
                let st =
                    unsafe { spume_sim_add_solid_sphere(sim, b.ptr(&c) as *const f32, r, &mut id) };
                self.check("spume_sim_add_solid_sphere", st, sim, before);
                if st == SPUME_OK {
                    self.slots[i.unwrap()].solids.push(id);
                }
            }
            4 => self.add_mesh(b, i, before),
            5 => {
                let solids = self.known(i, |s| &s.solids);
                let id = self.id(b, &solids);
                let (m, layout) = laid_out(b);
                let mp = b.ptr(&m) as *const f32;
                // SAFETY: NULL or 16 floats.
                let st = if b.chance(2) {
                    unsafe { spume_sim_set_solid_transform(sim, id, mp, layout) }
                } else {
                    unsafe { spume_sim_place_solid(sim, id, mp, layout) }
                };
                self.check("spume_sim_set_solid_transform/place_solid", st, sim, before);
            }
            6 => {
                let solids = self.known(i, |s| &s.solids);
                let id = self.id(b, &solids);
                // SAFETY: a live handle or NULL.
                let st = unsafe { spume_sim_remove_solid(sim, id) };
                self.check("spume_sim_remove_solid", st, sim, before);
            }
            7 | 8 => {
                // SAFETY: plain data, filled by spume_emitter_desc_init.
                let mut e: SpumeEmitterDesc = unsafe { std::mem::zeroed() };
                let (abi, size) = if b.chance(16) {
                    (b.u32(), b.struct_size(size_of::<SpumeEmitterDesc>()))
                } else {
                    (SPUME_ABI_VERSION, size_of::<SpumeEmitterDesc>())
                };
                // SAFETY: a full-size desc.
                let st = unsafe { spume_emitter_desc_init(&mut e, abi, size) };
                self.check("spume_emitter_desc_init", st, std::ptr::null_mut(), None);
                if st != SPUME_OK {
                    // SAFETY: as above.
                    unsafe {
                        spume_emitter_desc_init(
                            &mut e,
                            SPUME_ABI_VERSION,
                            size_of::<SpumeEmitterDesc>(),
                        )
                    };
                }
                let c = self.point(b, i);
                e.transform[12..15].copy_from_slice(&c);
                e.rate = [0.0, 0.001, 0.01][b.below(3)];
                e.velocity = [0.0, -1.0, 0.0];
                e.shape = b.enum_u32(3);
                for _ in 0..b.below(4) {
                    match b.below(10) {
                        0 => e.struct_size = b.struct_size(size_of::<SpumeEmitterDesc>()),
                        1 => e.half_extents[b.below(3)] = b.f32(),
                        2 => e.radius = b.f32(),
                        3 => e.half_height = b.f32(),
                        4 => e.transform = matrix(b),
                        5 => e.matrix_layout = b.enum_u32(2),
                        6 => e.velocity[b.below(3)] = b.f32(),
                        7 => e.rate = b.f32(),
                        8 => e.enabled = b.enum_u32(2),
                        _ => e.radius = 1.0,
                    }
                }
                let mut id = 0u32;
                // SAFETY: NULL or a full-size desc.
                let st = unsafe { spume_sim_add_emitter(sim, b.ptr(&e), &mut id) };
                self.check("spume_sim_add_emitter", st, sim, before);
                if st == SPUME_OK {
                    self.slots[i.unwrap()].emitters.push(id);
                }
            }
            9 => {
                let em = self.known(i, |s| &s.emitters);
                let id = self.id(b, &em);
                let st = match b.below(3) {
                    0 => {
                        let (m, layout) = laid_out(b);
                        // SAFETY: NULL or 16 floats.
                        unsafe {
                            spume_sim_set_emitter_transform(
                                sim,
                                id,
                                b.ptr(&m) as *const f32,
                                layout,
                            )
                        }
                    }
                    // SAFETY: a live handle or NULL.
                    1 => unsafe { spume_sim_set_emitter_enabled(sim, id, b.enum_u32(2)) },
                    // SAFETY: as above.
                    _ => unsafe { spume_sim_remove_emitter(sim, id) },
                };
                self.check("emitter edit", st, sim, before);
            }
            10 => {
                let (lo, hi) = self.boxed(b, i);
                let mut id = 0u32;
                // SAFETY: NULL or 3 floats each.
                let st = unsafe {
                    spume_sim_add_kill_box(sim, lo.as_ptr(), b.ptr(&hi) as *const f32, &mut id)
                };
                self.check("spume_sim_add_kill_box", st, sim, before);
                if st == SPUME_OK {
                    self.slots[i.unwrap()].kills.push(id);
                }
            }
            11 => {
                let k = self.known(i, |s| &s.kills);
                let id = self.id(b, &k);
                // SAFETY: a live handle or NULL.
                let st = unsafe { spume_sim_remove_kill_region(sim, id) };
                self.check("spume_sim_remove_kill_region", st, sim, before);
            }
            12 | 13 => {
                // SAFETY: plain data, filled by spume_force_field_desc_init.
                let mut f: SpumeForceFieldDesc = unsafe { std::mem::zeroed() };
                let (abi, size) = if b.chance(16) {
                    (b.u32(), b.struct_size(size_of::<SpumeForceFieldDesc>()))
                } else {
                    (SPUME_ABI_VERSION, size_of::<SpumeForceFieldDesc>())
                };
                // SAFETY: a full-size desc.
                let st = unsafe { spume_force_field_desc_init(&mut f, abi, size) };
                self.check(
                    "spume_force_field_desc_init",
                    st,
                    std::ptr::null_mut(),
                    None,
                );
                if st != SPUME_OK {
                    // SAFETY: as above.
                    unsafe {
                        spume_force_field_desc_init(
                            &mut f,
                            SPUME_ABI_VERSION,
                            size_of::<SpumeForceFieldDesc>(),
                        )
                    };
                }
                f.kind = b.enum_u32(2);
                f.center = self.point(b, i);
                f.strength = [1.0, -5.0, 50.0][b.below(3)];
                f.swirl = 3.0;
                for _ in 0..b.below(4) {
                    match b.below(11) {
                        0 => f.struct_size = b.struct_size(size_of::<SpumeForceFieldDesc>()),
                        1 => f.center[b.below(3)] = b.f32(),
                        2 => f.axis[b.below(3)] = b.f32(),
                        3 => f.radius = b.f32(),
                        4 => f.swirl = b.f32(),
                        5 => f.inward = b.f32(),
                        6 => f.lift = b.f32(),
                        7 => f.ramp_start = b.f32(),
                        8 => f.ramp_duration = b.f32(),
                        9 => f.strength = b.f32(),
                        _ => f.axis = [0.0; 3],
                    }
                }
                let fp = b.ptr(&f);
                if b.chance(2) {
                    let mut id = 0u32;
                    // SAFETY: NULL or a full-size desc.
                    let st = unsafe { spume_sim_add_force_field(sim, fp, &mut id) };
                    self.check("spume_sim_add_force_field", st, sim, before);
                    if st == SPUME_OK {
                        self.slots[i.unwrap()].fields.push(id);
                    }
                } else {
                    let ff = self.known(i, |s| &s.fields);
                    let id = self.id(b, &ff);
                    // SAFETY: as above.
                    let st = unsafe { spume_sim_set_force_field(sim, id, fp) };
                    self.check("spume_sim_set_force_field", st, sim, before);
                }
            }
            14 => {
                let ff = self.known(i, |s| &s.fields);
                let id = self.id(b, &ff);
                // SAFETY: a live handle or NULL.
                let st = unsafe { spume_sim_remove_force_field(sim, id) };
                self.check("spume_sim_remove_force_field", st, sim, before);
            }
            _ => {
                let g = if b.chance(2) {
                    [0.0, -9.81, 0.0]
                } else {
                    [b.f32(), b.f32(), b.f32()]
                };
                // SAFETY: NULL or 3 floats.
                let st = unsafe { spume_sim_set_gravity(sim, b.ptr(&g) as *const f32) };
                self.check("spume_sim_set_gravity", st, sim, before);
            }
        }
    }

    fn add_mesh(&mut self, b: &mut Bytes, i: Option<usize>, before: Option<Snap>) {
        let sim = self.sim_of(i);
        let c = self.point(b, i);
        let h = if b.chance(16) { b.f32() } else { 0.06 };
        let mut pos: Vec<[f32; 3]> = (0..8)
            .map(|k| {
                [
                    c[0] + if k & 1 != 0 { h } else { -h },
                    c[1] + if k & 2 != 0 { h } else { -h },
                    c[2] + if k & 4 != 0 { h } else { -h },
                ]
            })
            .collect();
        // A closed cube, outward-facing triangles.
        let mut idx: Vec<u32> = vec![
            0, 2, 1, 1, 2, 3, 4, 5, 6, 5, 7, 6, 0, 1, 4, 1, 5, 4, 2, 6, 3, 3, 6, 7, 0, 4, 2, 2, 4,
            6, 1, 3, 5, 3, 7, 5,
        ];
        let mut nv = pos.len();
        let mut ni = idx.len();
        for _ in 0..b.below(4) {
            match b.below(9) {
                0 => {
                    if !idx.is_empty() {
                        let k = b.below(idx.len().min(256));
                        idx[k] = b.u32();
                    }
                }
                1 => {
                    idx.truncate(idx.len().saturating_sub(3));
                    ni = idx.len();
                }
                2 => ni = b.below(ni.min(255) + 1),
                3 => nv = b.below(nv.min(255) + 1),
                4 => pos[b.below(8)][b.below(3)] = b.f32(),
                5 => {
                    // Counts the library must refuse before reading the arrays.
                    if b.chance(2) {
                        nv = (1 << 28) + 1;
                    } else {
                        ni = usize::MAX;
                    }
                }
                6 => {
                    // Degenerate: every vertex at one point.
                    let p = pos[0];
                    pos.iter_mut().for_each(|q| *q = p);
                }
                7 => idx.iter_mut().for_each(|v| *v = 0),
                _ => {
                    // Flip every triangle (inside out).
                    for t in idx.chunks_mut(3) {
                        t.swap(0, 1);
                    }
                }
            }
        }
        // A mesh much larger than dx * 250 builds a 256^3-node distance cache (a valid input that
        // costs seconds, tens under AddressSanitizer): one such mesh per case.
        let ext = pos
            .iter()
            .flatten()
            .zip(c.iter().cycle())
            .fold(0f32, |e, (p, c)| e.max((p - c).abs()));
        if ext > 4.0 {
            if self.big_mesh {
                pos.iter_mut()
                    .for_each(|p| *p = [c[0] + 0.05, c[1] - 0.05, c[2]]);
                pos[1][0] += 0.05;
                pos[2][1] += 0.05;
                pos[4][2] += 0.05;
            }
            self.big_mesh = true;
        }
        // Counts within the arrays, or above the limits (refused before any read).
        ni = ni.min(idx.len()).max(if ni > 1 << 30 { ni } else { 0 });
        nv = nv.min(pos.len()).max(if nv > 1 << 28 { nv } else { 0 });
        let pp = if b.chance(16) {
            std::ptr::null()
        } else {
            pos.as_ptr() as *const f32
        };
        let ip = if b.chance(16) {
            std::ptr::null()
        } else {
            idx.as_ptr()
        };
        let mut id = 0u32;
        // SAFETY: pos holds >= nv vertices and idx >= ni indices, except counts above the
        // documented limits, which the library refuses before reading.
        let st = unsafe { spume_sim_add_solid_mesh(sim, pp, nv, ip, ni, &mut id) };
        self.check("spume_sim_add_solid_mesh", st, sim, before);
        if st == SPUME_OK {
            self.slots[i.unwrap()].solids.push(id);
        }
    }

    fn host_water(&mut self, b: &mut Bytes) {
        let i = self.pick(b);
        let sim = self.sim_of(i);
        // SAFETY: plain data, filled by spume_water_input_init.
        let mut w: SpumeWaterInput = unsafe { std::mem::zeroed() };
        let (abi, size) = if b.chance(16) {
            (b.u32(), b.struct_size(size_of::<SpumeWaterInput>()))
        } else {
            (SPUME_ABI_VERSION, size_of::<SpumeWaterInput>())
        };
        // SAFETY: a full-size input.
        let st = unsafe { spume_water_input_init(&mut w, abi, size) };
        self.check("spume_water_input_init", st, std::ptr::null_mut(), None);
        if st != SPUME_OK {
            // SAFETY: as above.
            unsafe {
                spume_water_input_init(&mut w, SPUME_ABI_VERSION, size_of::<SpumeWaterInput>())
            };
        }
        let n = [0usize, 1, 2, 10, 64, 200, 300][b.below(7)];
        let (lo, hi) = i.map_or(([0.0; 3], [0.5; 3]), |i| {
            (self.slots[i].info.domain_min, self.slots[i].info.domain_max)
        });
        // A sloshing layer in the lower third of the domain.
        let phase = b.byte() as f32 * 0.1;
        let mut x = Vec::with_capacity(n);
        let mut v = Vec::with_capacity(n);
        for k in 0..n {
            let u = (k as f32 * 0.618_034).fract();
            let s = (k as f32 * 0.414_213_5).fract();
            let t = (k as f32 * 0.732_050_8).fract();
            x.push([
                lo[0] + u * (hi[0] - lo[0]),
                lo[1] + t * 0.3 * (hi[1] - lo[1]),
                lo[2] + s * (hi[2] - lo[2]),
            ]);
            v.push([(phase + u * 6.0).sin(), (phase + s * 6.0).cos() * 0.5, 0.0]);
        }
        let (base, last_n) = i.map_or((1, 0), |i| self.slots[i].host_last);
        let start = if b.chance(2) && last_n > 0 {
            base
        } else {
            i.map_or(1, |i| self.slots[i].host_next_id)
        };
        let mut ids: Vec<u64> = (0..n as u64).map(|k| start + k).collect();
        let forces: Vec<[f32; 3]> = (0..n).map(|_| [0.0, 0.5, 0.0]).collect();
        let mut count = n;
        let mut use_ids = b.byte() % 4 != 0;
        let mut use_forces = b.chance(3);
        for _ in 0..b.below(4) {
            match b.below(10) {
                0 if n > 0 => x[b.below(256) % n][b.below(3)] = b.f32(),
                1 if n > 0 => v[b.below(256) % n][b.below(3)] = b.f32(),
                2 if n > 1 => ids[1] = ids[0],
                3 => w.particle_radius = b.f32(),
                4 => w.abi_version = b.u32(),
                5 => w.struct_size = b.struct_size(size_of::<SpumeWaterInput>()),
                6 => {
                    // Counts the library must refuse before reading.
                    count = match b.below(3) {
                        0 => usize::MAX,
                        1 => u32::MAX as usize + 1,
                        _ => i
                            .and_then(|i| self.slots[i].cap)
                            .filter(|&c| c < n)
                            .map_or(usize::MAX / 2, |c| c + 1),
                    };
                }
                7 => use_ids = !use_ids,
                8 => use_forces = !use_forces,
                _ => count = b.below(n + 1),
            }
        }
        let null = |b: &mut Bytes, p: *const f32| if b.chance(24) { std::ptr::null() } else { p };
        w.count = count;
        w.positions = null(b, x.as_ptr() as *const f32);
        w.velocities = null(b, v.as_ptr() as *const f32);
        w.ids = if use_ids {
            ids.as_ptr()
        } else {
            std::ptr::null()
        };
        w.forces = if use_forces {
            forces.as_ptr() as *const f32
        } else {
            std::ptr::null()
        };
        let before = self.before(i);
        let wp = b.ptr(&w);
        // SAFETY: NULL or a full-size input whose arrays hold `count` entries (or a count the
        // library refuses before reading).
        let st = unsafe { spume_sim_set_water_particles(sim, wp) };
        self.check("spume_sim_set_water_particles", st, sim, before);
        if st == SPUME_OK {
            let s = &mut self.slots[i.unwrap()];
            assert!(s.host, "host water accepted by a simulated-water sim");
            if use_ids {
                s.host_last = (start, count);
                s.host_next_id = s.host_next_id.max(start + count as u64);
            }
        }
    }

    fn read(&mut self, b: &mut Bytes) {
        let i = self.pick(b);
        let sim = self.sim_of(i);
        let Some(before) = self.before(i) else {
            // NULL handle: every read is refused.
            // SAFETY: plain data.
            let mut f: SpumeFoamBuffer = unsafe { std::mem::zeroed() };
            // SAFETY: NULL handle.
            let st = unsafe { spume_sim_get_foam_buffer(sim, &mut f) };
            assert_eq!(st, SPUME_ERR_NULL_ARGUMENT);
            self.check("spume_sim_get_foam_buffer(NULL)", st, sim, None);
            let mut h = 0u64;
            // SAFETY: NULL handle.
            let st = unsafe { spume_sim_state_hash(sim, &mut h) };
            assert_eq!(st, SPUME_ERR_NULL_ARGUMENT);
            return;
        };
        match b.below(9) {
            0 => {
                // SAFETY: plain data.
                let mut f: SpumeFoamBuffer = unsafe { std::mem::zeroed() };
                let null = b.chance(8);
                // SAFETY: a live handle; out NULL or writable.
                let st = unsafe {
                    spume_sim_get_baseline_foam_buffer(
                        sim,
                        if null { std::ptr::null_mut() } else { &mut f },
                    )
                };
                self.check_read("spume_sim_get_baseline_foam_buffer", st, sim, before);
                if st == SPUME_OK && f.count > 0 {
                    assert!(!f.positions.is_null() && !f.ids.is_null());
                }
            }
            1 => {
                let count = before.stats[3] as usize;
                let cap = match b.below(5) {
                    0 => 0,
                    1 => count.saturating_sub(1),
                    2 => count + 5,
                    _ => count,
                };
                let mut dst = vec![SpumeFoamParticle::default(); cap];
                let mut got = 7usize;
                let dp = if b.chance(8) {
                    std::ptr::null_mut()
                } else {
                    dst.as_mut_ptr()
                };
                let op = if b.chance(16) {
                    std::ptr::null_mut()
                } else {
                    &mut got
                };
                // SAFETY: dst holds cap records (or is NULL).
                let st = unsafe { spume_sim_copy_foam(sim, dp, cap, op) };
                self.check_read("spume_sim_copy_foam", st, sim, before);
                if st == SPUME_OK {
                    assert_eq!(got, count);
                } else if st == SPUME_ERR_BUFFER_TOO_SMALL {
                    assert_eq!(got, count);
                    assert!(cap < count);
                }
            }
            2 => {
                let kind = b.enum_u32(4);
                let mut m = SpumeScreenMap {
                    width: 0,
                    height: 0,
                    spacing: 0.0,
                };
                // SAFETY: a live handle; no data with capacity 0.
                let st =
                    unsafe { spume_sim_get_screen_map(sim, kind, std::ptr::null_mut(), 0, &mut m) };
                self.check_read("spume_sim_get_screen_map", st, sim, before);
                let need = (m.width as usize) * (m.height as usize);
                if st == SPUME_ERR_BUFFER_TOO_SMALL || (st == SPUME_OK && need == 0) {
                    let cap = match b.below(4) {
                        0 => need.saturating_sub(1),
                        1 => need + 3,
                        _ => need,
                    };
                    let mut data = vec![f32::NAN; cap];
                    let dp = if b.chance(16) {
                        std::ptr::null_mut()
                    } else {
                        data.as_mut_ptr()
                    };
                    let mp = if b.chance(16) {
                        std::ptr::null_mut()
                    } else {
                        &mut m
                    };
                    // SAFETY: data holds cap floats (or is NULL).
                    let st = unsafe { spume_sim_get_screen_map(sim, kind, dp, cap, mp) };
                    self.check_read("spume_sim_get_screen_map", st, sim, before);
                    if st == SPUME_OK && kind == SPUME_SCREEN_MAP_CANDIDATES {
                        assert!(data[..need]
                            .iter()
                            .all(|&c| c == 0.0 || c == 1.0 || c == 2.0));
                    }
                }
            }
            3 => {
                let mut info = SpumeSimInfo {
                    struct_size: b.struct_size(size_of::<SpumeSimInfo>()),
                    ..Default::default()
                };
                let op = if b.chance(16) {
                    std::ptr::null_mut()
                } else {
                    &mut info
                };
                // SAFETY: a full-size info (or NULL).
                let st = unsafe { spume_sim_get_info(sim, op) };
                self.check_read("spume_sim_get_info", st, sim, before);
            }
            4 => {
                let mut st_out = SpumeStats {
                    struct_size: b.struct_size(size_of::<SpumeStats>()),
                    ..Default::default()
                };
                let op = if b.chance(16) {
                    std::ptr::null_mut()
                } else {
                    &mut st_out
                };
                // SAFETY: a full-size stats struct (or NULL).
                let st = unsafe { spume_sim_get_stats(sim, op) };
                self.check_read("spume_sim_get_stats", st, sim, before);
            }
            5 => {
                let lens = [0usize, 1, 2, 16, 512];
                let len = lens[b.below(lens.len())];
                let mut buf = vec![0x7f as c_char; len.max(1)];
                let bp = if b.chance(8) {
                    std::ptr::null_mut()
                } else {
                    buf.as_mut_ptr()
                };
                // SAFETY: buf holds len bytes (or is NULL).
                let need = unsafe { spume_last_error(sim, bp, len) };
                assert!(need >= 1);
                if !bp.is_null() && len > 0 {
                    assert!(buf[..len].contains(&0), "last_error left buf unterminated");
                }
                self.check_read("spume_last_error", SPUME_OK, sim, before);
            }
            6 => {
                let v = b.u32();
                // SAFETY: a live handle.
                let st = unsafe { spume_sim_set_numerical_guard(sim, v) };
                self.check("spume_sim_set_numerical_guard", st, sim, Some(before));
                if st == SPUME_OK {
                    // The guard keeps a finite state finite; turned on over a state that blew up
                    // while it was off, it promises nothing about that state.
                    self.slots[i.unwrap()].guard = v == 1 && state_is_finite(sim);
                }
            }
            7 => {
                let (cb, user): (SpumeLogFn, *mut c_void) = if b.chance(2) {
                    (Some(log_cb), 0x5eed as *mut c_void)
                } else {
                    (None, std::ptr::null_mut())
                };
                // SAFETY: a live handle; the callback outlives it.
                let st = unsafe { spume_sim_set_log_callback(sim, cb, user) };
                self.check("spume_sim_set_log_callback", st, sim, Some(before));
            }
            _ => {
                let mut h = 0u64;
                let hp = if b.chance(8) {
                    std::ptr::null_mut()
                } else {
                    &mut h
                };
                // SAFETY: a live handle.
                let st = unsafe { spume_sim_state_hash(sim, hp) };
                self.check_read("spume_sim_state_hash", st, sim, before);
            }
        }
    }

    /// `spume_sim_save`, then `spume_sim_load` of the file as written (it must be the saved state)
    /// or broken: cut, a byte changed, bytes appended, or a payload byte or float changed with
    /// the checksum made right again (that reaches the decoder); or of paths that are not
    /// checkpoints. Changes stay past the description (`CKP_DESC`): a changed grid size is
    /// refused by the decoder, but only after the grid is made, up to 64 M cells.
    fn checkpoint(&mut self, b: &mut Bytes) {
        let dir = self.scene_dir.get_or_insert_with(scene_dir).clone();
        let path = dir.join("state.spumeckp");
        let _ = std::fs::remove_file(&path);
        let i = self.pick(b);
        let sim = self.sim_of(i);
        let save_to = match b.below(16) {
            0 => None,
            1 => Some(dir.join("no/such/dir/state")),
            2 => Some(dir.clone()),
            _ => Some(path.clone()),
        };
        let c = save_to
            .as_ref()
            .map(|p| CString::new(p.to_str().unwrap()).unwrap());
        let before = self.before(i);
        // SAFETY: a live handle or NULL; a NUL-terminated path or NULL.
        let st =
            unsafe { spume_sim_save(sim, c.as_ref().map_or(std::ptr::null(), |c| c.as_ptr())) };
        match before {
            Some(s) => self.check_read("spume_sim_save", st, sim, s),
            None => self.check("spume_sim_save", st, sim, None),
        }
        let saved = st == SPUME_OK && save_to.as_ref() == Some(&path);
        if i.is_none() || save_to.as_ref() != Some(&path) {
            assert_ne!(
                st, SPUME_OK,
                "spume_sim_save succeeded without a sim or a path"
            );
        }
        if let Some(p) = &save_to {
            let mut tmp = p.clone().into_os_string();
            tmp.push(".tmp");
            assert!(
                !std::path::Path::new(&tmp).exists(),
                "spume_sim_save left {tmp:?}"
            );
        }
        let intact = saved && b.chance(2);
        if saved && !intact {
            let mut f = std::fs::read(&path).expect("read the checkpoint");
            let at =
                |b: &mut Bytes, lo: usize, n: usize| lo + b.raw_u32() as usize % (n - lo).max(1);
            match b.below(6) {
                0 => {
                    let k = at(b, 0, f.len());
                    f.truncate(k);
                }
                1 => {
                    let k = at(b, 0, f.len());
                    f[k] ^= b.byte() | 1;
                }
                2 => f.extend((0..1 + b.below(16)).map(|_| b.byte())),
                _ => {
                    let lo = CKP_HEADER + CKP_DESC;
                    if f.len() >= lo + 4 {
                        let k = at(b, lo, f.len() - 3);
                        if b.chance(2) {
                            f[k] ^= b.byte() | 1;
                        } else {
                            f[k..k + 4].copy_from_slice(&b.f32().to_le_bytes());
                        }
                        let sum = fnv1a(&f[CKP_HEADER..]);
                        f[20..28].copy_from_slice(&sum.to_le_bytes());
                    }
                }
            }
            std::fs::write(&path, &f).expect("write the checkpoint");
        }
        let which = b.below(16);
        let ours = which >= 5;
        let load_from = match which {
            0 => None,
            1 => Some(CString::new("/dev/zero").unwrap()),
            2 => Some(CString::new(dir.join("missing.spumeckp").to_str().unwrap()).unwrap()),
            3 => Some(CString::new(dir.to_str().unwrap()).unwrap()),
            4 => Some(CString::new(dir.join("u_corridor.obj").to_str().unwrap()).unwrap()),
            _ => Some(CString::new(path.to_str().unwrap()).unwrap()),
        };
        let null_out = b.chance(32);
        let mut out: *mut SpumeSim = 0x1 as *mut SpumeSim;
        // SAFETY: a NUL-terminated path or NULL; out is writable or NULL.
        let st = unsafe {
            spume_sim_load(
                load_from.as_ref().map_or(std::ptr::null(), |c| c.as_ptr()),
                if null_out {
                    std::ptr::null_mut()
                } else {
                    &mut out
                },
            )
        };
        self.check("spume_sim_load", st, std::ptr::null_mut(), None);
        if null_out || !(ours && saved) {
            assert_ne!(
                st, SPUME_OK,
                "spume_sim_load loaded what was not a checkpoint"
            );
        }
        if intact && ours && !null_out {
            assert_eq!(st, SPUME_OK, "a checkpoint as written was refused");
        }
        if null_out {
            return;
        }
        if st != SPUME_OK {
            assert!(out.is_null(), "failed load left *out_sim set");
            return;
        }
        assert!(!out.is_null() && out as usize != 1);
        let from = &self.slots[i.expect("saved from a slot")];
        let (host, cap) = (from.host, from.cap);
        if intact {
            assert_eq!(
                snap(out).hash,
                snap(from.sim).hash,
                "the loaded state is not the saved one"
            );
        }
        let copy = intact.then(|| {
            (
                from.guard,
                from.solids.clone(),
                from.emitters.clone(),
                from.fields.clone(),
                from.kills.clone(),
            )
        });
        if self.slots.len() >= 3 {
            // SAFETY: a live handle, destroyed once.
            unsafe { spume_sim_destroy(out) };
            return;
        }
        self.add_slot(out, host, cap);
        let s = self.slots.last_mut().unwrap();
        match copy {
            Some((guard, solids, emitters, fields, kills)) => {
                s.guard = guard;
                (s.solids, s.emitters, s.fields, s.kills) = (solids, emitters, fields, kills);
            }
            // A changed file may hold any numbers: no finiteness is asked of it.
            None => s.guard = false,
        }
        check_buffers(self.slots.last().unwrap());
    }

    fn handle_free(&mut self, b: &mut Bytes) {
        match b.below(4) {
            0 => {
                let s = b.u32();
                // SAFETY: returns a static string.
                let name = unsafe { CStr::from_ptr(spume_status_name(s)) };
                assert!(name.to_str().unwrap().starts_with("SPUME_"));
            }
            1 => {
                assert_eq!(spume_abi_version(), SPUME_ABI_VERSION);
                // SAFETY: a static string.
                let v = unsafe { CStr::from_ptr(spume_version_string()) };
                assert!(!v.to_bytes().is_empty());
            }
            _ => {
                // Every *_init with hostile versions and sizes (full-size buffers, or NULL).
                let abi = if b.chance(2) {
                    SPUME_ABI_VERSION
                } else {
                    b.u32()
                };
                let null = b.chance(8);
                let mut buf = [0u64; 64];
                let p = if null {
                    std::ptr::null_mut()
                } else {
                    buf.as_mut_ptr() as *mut c_void
                };
                let which = b.below(5);
                let own = [
                    size_of::<SpumeSimDesc>(),
                    size_of::<SpumeCameraDesc>(),
                    size_of::<SpumeEmitterDesc>(),
                    size_of::<SpumeForceFieldDesc>(),
                    size_of::<SpumeWaterInput>(),
                ][which];
                assert!(own <= size_of::<[u64; 64]>());
                let size = b.struct_size(own);
                // SAFETY: buf is larger than every desc; init writes at most the desc's own size.
                let st = unsafe {
                    match which {
                        0 => spume_sim_desc_init(p as *mut SpumeSimDesc, abi, size),
                        1 => spume_camera_desc_init(p as *mut SpumeCameraDesc, abi, size),
                        2 => spume_emitter_desc_init(p as *mut SpumeEmitterDesc, abi, size),
                        3 => spume_force_field_desc_init(p as *mut SpumeForceFieldDesc, abi, size),
                        _ => spume_water_input_init(p as *mut SpumeWaterInput, abi, size),
                    }
                };
                self.check("*_desc_init", st, std::ptr::null_mut(), None);
                if st == SPUME_OK {
                    assert!(!null && abi == SPUME_ABI_VERSION);
                    assert_eq!(buf[0] as usize, size, "struct_size not the caller's");
                }
                // The smallest layout accepted: SpumeSimDesc's ABI 2 layout ends before the
                // appended pressure_preconditioner; the others have one layout.
                let least = if which == 0 {
                    std::mem::offset_of!(SpumeSimDesc, pressure_preconditioner)
                } else {
                    own
                };
                if size < least {
                    assert_ne!(st, SPUME_OK, "init accepted size {size} < {least}");
                }
            }
        }
    }
}

/// Runs one case: decodes `data` into calls and checks each. Panics on a broken invariant.
pub fn run(data: &[u8]) -> Tally {
    let mut b = Bytes { data, pos: 0 };
    let mut r = Run {
        trace: std::env::var_os("SPUME_FUZZ_TRACE").is_some(),
        last: std::time::Instant::now(),
        big_mesh: false,
        slots: Vec::new(),
        tally: Tally::default(),
        scene_dir: None,
    };
    let bad_logs = LOG_BAD.load(Ordering::Relaxed);
    // At most 64 calls and 3 simulations per case: cases stay fast, sequences still long.
    let mut ops = 0;
    while !b.done() && ops < 64 {
        ops += 1;
        let op = if r.slots.is_empty() && b.byte() % 4 != 0 {
            0
        } else {
            b.below(32)
        };
        match op {
            0 | 1 if r.slots.len() >= 3 => r.destroy(&mut b),
            0 => r.create(&mut b),
            1 => r.create_from_scene(&mut b),
            2 => r.destroy(&mut b),
            3..=10 => r.step(&mut b),
            11 | 12 => r.camera(&mut b),
            13..=20 => r.scene_edit(&mut b),
            21 | 22 => r.host_water(&mut b),
            23..=29 => r.read(&mut b),
            30 => r.handle_free(&mut b),
            _ => r.checkpoint(&mut b),
        }
        if let Some(i) = r.pick(&mut b) {
            check_buffers(&r.slots[i]);
        }
    }
    for s in &r.slots {
        check_buffers(s);
        r.tally.final_hashes.push(snap(s.sim).hash);
    }
    for s in r.slots.drain(..) {
        // SAFETY: live handles, destroyed once.
        unsafe { spume_sim_destroy(s.sim) };
    }
    assert_eq!(
        LOG_BAD.load(Ordering::Relaxed),
        bad_logs,
        "a log callback got a bad level, user pointer or message"
    );
    r.tally
}
