//! `spume`: run the paper's scenes or a scene file, writing preview images, PLY particles and
//! per-frame stats; list the presets; add foam to a water cache; benchmark.

use clap::{Args, CommandFactory, Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressStyle};
use spume::foam::metrics::FoamMetrics;
use spume::math::Vec3;
use spume::render::animation::Animation;
use spume::render::preview::{render_frame, with_viewport, ColorMode, FrameStyle, Image};
use spume::scene::{presets, Scene};
use spume::screen::MapKind;
use spume::{Error, PressurePreconditioner, Simulation, StepStats};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Instant;

/// Counts the live heap for `spume soak` (a leak grows it; resident memory also moves with the
/// allocator's arenas).
#[global_allocator]
static HEAP: spume::ffi::heap::CountingAlloc = spume::ffi::heap::CountingAlloc;

#[path = "spume/resume.rs"]
mod resume;
#[path = "spume/soak.rs"]
mod soak;

/// Turbulent foam on FLIP water (Kim et al. 2022): scenes, water caches, benchmarks.
#[derive(Parser)]
#[command(
    name = "spume",
    version,
    override_usage = "spume <COMMAND>",
    after_help = "`spume <command> --help` explains a command and its options."
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

/// A flag given twice is not an error: the last one counts (`args_override_self`).
#[derive(Subcommand)]
enum Command {
    /// Run a preset or a scene file, writing images, particles and stats
    #[command(after_long_help = RUN_HELP, args_override_self = true)]
    Run(RunArgs),
    /// List the presets, one line each
    Scenes,
    /// Time DB128 and a preset per step and stage, or the foam alone (--host-water)
    #[command(after_long_help = BENCH_HELP, args_override_self = true)]
    Bench(BenchArgs),
    /// Add foam to a water cache on disk (a PLY sequence)
    #[command(after_long_help = FOAM_HELP, args_override_self = true)]
    Foam(FoamArgs),
    /// Step a small busy scene many times, watching memory and particle counts
    #[command(after_long_help = soak::SOAK_HELP, args_override_self = true)]
    Soak(soak::SoakArgs),
}

const RUN_HELP: &str = "\
run steps the scene frame by frame (whole steps of at most the scene's dt) and writes into DIR
(default out/<scene>): frame_NNNN.png, water_NNNN.ply, foam_NNNN.ply and stats.jsonl (with the
foam's measures: clumping, slip, spread, symmetry), maps/*_NNNN.png (--maps) and scene.toml;
--png/--ply/--maps choose which (without any, the scene's [output] table: by default --png --ply).
--compare also carries the foam without the angular method (foam_baseline_NNNN.ply,
compare_NNNN.png: with | without) and prints both sets' measures. With PNG output,
animation.png (an APNG of every frame at the run's fps; the side-by-side with --compare) is
written too, unless --no-animation. --viewport WxH renders (and finds foam) at another size: the
vertical view is kept, the screen maps follow the viewport.
Ctrl-C finishes the current frame and stops (exit 130); every file written is complete.
--checkpoint-every K saves the whole simulation to DIR/checkpoint.spumeckp after every K-th frame
(and when Ctrl-C stops the run), with the run's settings in DIR/resume.toml; `spume run --resume
DIR [--threads N]` continues from the last checkpoint (on N workers if given; the results do not
depend on it): the frames after it, stats.jsonl and animation.png come
out as an uninterrupted run writes them (stats.jsonl's timings aside).";

const FOAM_HELP: &str = "\
foam adds foam to a water cache on disk, one step per cache frame: <CACHE> is a directory of PLY
files, or a pattern with a # run or %04d (frame_####.ply), one file per frame at --fps frames a
second, with x y z and a velocity (vx vy vz or velocity_x ...; an integer id is used when
present). The camera comes from the scene's [camera] (its [sim] gives the domain and cell size,
its [foam] the foam settings; its water is ignored) or from --eye/--target; without a scene the
domain is the cache's bounds (padded) and the cell size twice the particle spacing unless
--cell-size. Particles outside the domain are left out, with a warning. It writes into DIR
(default out/foam-<cache name>) foam_NNNN.ply, frame_NNNN.png, animation.png and stats.jsonl
like run (--ply/--png choose; not the water, which is yours).";

const BENCH_HELP: &str = "\
bench runs DB128 and one preset (default tornado, at preview where the preset has it; DB128 is
skipped with --preset-only) for --steps steps and prints the
median seconds per step and per stage over all but the first 5 steps, the median pressure
iterations, the foam count and the peak RSS. --threads 1,2 and --preconditioner mic0,multigrid
time every combination in one run. --json prints one JSON object per configuration and line
instead: preset, size, grid, workers, preconditioner, dt, steps, timed_steps, median_s_per_step,
stages_s (per-stage medians, s), pressure_iterations (median a step) and pressure_iterations_max,
particles and foam (at the end), peak_rss_mb (during that configuration, on Linux; with --alternate
the group's), vector_unit (the foam kernels' build: avx2+fma or baseline; --vector-unit
baseline,auto times both). --alternate runs the configurations side by side, one simulation
each and a step of each in turn: the same work, so a busy machine slows them alike.
bench --host-water times the foam alone on water handed over as a host would (Eq. 17's wave
in a 2 x 0.25 x 1 m tank, 130 k particles), at 400x300 and 800x600 unless --viewport.";

/// `--preview | --paper | --tiny | --size NAME|base`: one at most.
#[derive(Args)]
#[group(id = "size_choice", multiple = false)]
struct SizeArgs {
    /// The preview size (the default where the scene defines it)
    #[arg(long)]
    preview: bool,
    /// The paper's size
    #[arg(long)]
    paper: bool,
    /// The test-only tiny size
    #[arg(long)]
    tiny: bool,
    /// A size the scene defines, or `base` for the scene's own values
    #[arg(long, value_name = "NAME|base")]
    size: Option<String>,
}

impl SizeArgs {
    /// The size asked for, if any.
    fn name(&self) -> Option<String> {
        [
            (self.preview, "preview"),
            (self.paper, "paper"),
            (self.tiny, "tiny"),
        ]
        .into_iter()
        .find(|(on, _)| *on)
        .map(|(_, n)| n.to_string())
        .or_else(|| self.size.clone())
    }
}

/// `--color` (ASCII case ignored): white foam; the foam's angular speed, blue to red (Fig. 14);
/// with the method white and the baseline red (Fig. 15).
#[derive(Clone, Copy, ValueEnum)]
enum Color {
    Plain,
    Angular,
    Comparison,
}

impl From<Color> for ColorMode {
    fn from(c: Color) -> ColorMode {
        match c {
            Color::Plain => ColorMode::Plain,
            Color::Angular => ColorMode::AngularSpeed,
            Color::Comparison => ColorMode::Comparison,
        }
    }
}

#[derive(Args)]
struct RunArgs {
    /// A preset (`spume scenes` lists them) or a scene file
    #[arg(value_name = "PRESET|SCENE.toml", required_unless_present = "resume")]
    scene: Option<String>,
    #[command(flatten)]
    size: SizeArgs,
    /// Frames to run [default: the scene's]
    #[arg(long, value_name = "N")]
    frames: Option<u32>,
    /// Frames per second [default: the scene's]
    #[arg(long, value_name = "F", allow_negative_numbers = true)]
    fps: Option<f32>,
    /// Where to write [default: the scene's [output] dir, else out/<scene>]
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Write the preview images
    #[arg(long)]
    png: bool,
    /// Write the water and foam particles
    #[arg(long)]
    ply: bool,
    /// Write the screen maps (maps/)
    #[arg(long)]
    maps: bool,
    /// Also run the foam without the angular method, and show both
    #[arg(long)]
    compare: bool,
    /// plain, angular, comparison [default: the scene's; --compare: comparison]
    #[arg(
        long,
        value_name = "MODE",
        ignore_case = true,
        hide_possible_values = true
    )]
    color: Option<Color>,
    /// Worker threads, 0 one per core [default: the scene's]
    #[arg(long, value_name = "N")]
    threads: Option<u32>,
    /// Render (and find foam) at this size in pixels, e.g. 800x600
    #[arg(long, value_name = "WxH", value_parser = viewport_arg)]
    viewport: Option<[u32; 2]>,
    /// No animation.png
    #[arg(long)]
    no_animation: bool,
    /// Save a checkpoint every K frames, for --resume
    #[arg(long, value_name = "K", value_parser = clap::value_parser!(u32).range(1..))]
    checkpoint_every: Option<u32>,
    /// Continue the run in DIR from its last checkpoint, with that run's settings (--threads
    /// may change: the results do not depend on it)
    #[arg(long, value_name = "DIR", conflicts_with_all = [
        "scene", "size_choice", "frames", "fps", "out", "png", "ply", "maps", "compare", "color",
        "viewport", "no_animation", "checkpoint_every",
    ])]
    resume: Option<PathBuf>,
}

#[derive(Args)]
struct BenchArgs {
    /// Steps to time (the first 5 are not counted)
    #[arg(long, value_name = "N", default_value_t = 60)]
    steps: usize,
    /// Worker threads; a list (1,2) times each
    #[arg(long, value_name = "N[,N]", default_value = "2", value_delimiter = ',')]
    threads: Vec<u32>,
    /// The preset timed after DB128 (db128: DB128 alone, at --size if given)
    #[arg(long, value_name = "NAME", default_value = "tornado")]
    preset: String,
    /// Time the preset alone, without DB128 first
    #[arg(long, conflicts_with = "host_water")]
    preset_only: bool,
    #[command(flatten)]
    size: SizeArgs,
    /// Pressure preconditioner: multigrid, mic0; a list times each [default: the scene's]
    #[arg(
        long,
        value_name = "P[,P]",
        value_delimiter = ',',
        ignore_case = true,
        conflicts_with = "host_water"
    )]
    preconditioner: Vec<Precon>,
    /// One JSON object per configuration, one per line, and nothing else on stdout
    #[arg(long)]
    json: bool,
    /// Time the foam alone, on host-fed water (Eq. 17's wave in a tank)
    #[arg(long, conflicts_with_all = ["preset", "size_choice"])]
    host_water: bool,
    /// Water particles, with --host-water
    #[arg(
        long,
        value_name = "N",
        default_value_t = 130_000,
        requires = "host_water"
    )]
    particles: usize,
    /// One camera size, with --host-water [default: 400x300 and 800x600]
    #[arg(long, value_name = "WxH", value_parser = viewport_arg, requires = "host_water")]
    viewport: Option<[u32; 2]>,
    /// The foam kernels' build: auto (AVX2 + FMA where the CPU has them) or baseline; a list
    /// (baseline,auto) times each
    #[arg(
        long,
        value_name = "UNIT[,UNIT]",
        default_value = "auto",
        value_delimiter = ',',
        ignore_case = true
    )]
    vector_unit: Vec<VectorUnit>,
    /// Run the configurations of --threads and --vector-unit side by side, one simulation each,
    /// a step of each in turn (the same work, so a busy machine slows them alike)
    #[arg(long, conflicts_with = "host_water")]
    alternate: bool,
}

/// `--vector-unit`: which build of the foam kernels runs (`spume::simd`).
#[derive(Clone, Copy, PartialEq, ValueEnum)]
enum VectorUnit {
    Auto,
    Baseline,
}

/// `--preconditioner`: the pressure PCG's preconditioner.
#[derive(Clone, Copy, ValueEnum)]
enum Precon {
    Multigrid,
    Mic0,
}

impl From<Precon> for PressurePreconditioner {
    fn from(p: Precon) -> Self {
        match p {
            Precon::Multigrid => PressurePreconditioner::Multigrid,
            Precon::Mic0 => PressurePreconditioner::Mic0,
        }
    }
}

#[derive(Args)]
struct FoamArgs {
    /// A directory of PLY files, or a pattern such as water_####.ply or water_%04d.ply
    #[arg(value_name = "CACHE")]
    cache: PathBuf,
    /// The frame rate the cache was written at
    #[arg(long, value_name = "F", allow_negative_numbers = true)]
    fps: f32,
    /// A scene file: its camera, domain, cell size and foam settings
    #[arg(long, value_name = "SCENE.toml")]
    scene: Option<String>,
    /// The camera's position, in metres
    #[arg(long, value_name = "X,Y,Z", value_parser = point_arg, allow_hyphen_values = true, requires = "target")]
    eye: Option<Vec3>,
    /// The point the camera looks at, in metres
    #[arg(long, value_name = "X,Y,Z", value_parser = point_arg, allow_hyphen_values = true, requires = "eye")]
    target: Option<Vec3>,
    /// The vertical field of view, with --eye/--target [default: 45]
    #[arg(long, value_name = "DEG", requires = "eye")]
    fov: Option<f32>,
    /// Camera size in pixels [default: the scene camera's, else 400x300]
    #[arg(long, value_name = "WxH", value_parser = viewport_arg)]
    viewport: Option<[u32; 2]>,
    /// Grid cell size (m) [default: the scene's, else 2 particle spacings]
    #[arg(long, value_name = "M", allow_negative_numbers = true)]
    cell_size: Option<f32>,
    /// Water particle radius (m) [default: from the cell size]
    #[arg(long, value_name = "M")]
    radius: Option<f32>,
    /// Stop after N cache frames [default: all]
    #[arg(long, value_name = "N")]
    frames: Option<u32>,
    /// Where to write [default: out/foam-<cache name>]
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
    /// Write the preview images (without --png/--ply: both)
    #[arg(long)]
    png: bool,
    /// Write the foam particles (without --png/--ply: both)
    #[arg(long)]
    ply: bool,
    /// Also run the foam without the angular method, and show both
    #[arg(long)]
    compare: bool,
    /// plain, angular, comparison [default: plain; --compare: comparison]
    #[arg(
        long,
        value_name = "MODE",
        ignore_case = true,
        hide_possible_values = true
    )]
    color: Option<Color>,
    /// Worker threads, 0 one per core [default: the scene's, else 0]
    #[arg(long, value_name = "N")]
    threads: Option<u32>,
    /// No animation.png
    #[arg(long)]
    no_animation: bool,
}

fn main() {
    let cli = Cli::parse();
    let r = match cli.command {
        // Without a command: the help, as `spume --help` gives it.
        None => {
            let _ = Cli::command().print_help();
            Ok(0)
        }
        Some(Command::Run(a)) => run(a),
        Some(Command::Scenes) => scenes(),
        Some(Command::Bench(a)) => bench(a),
        Some(Command::Foam(a)) => foam(a),
        Some(Command::Soak(a)) => soak::soak(a),
    };
    match r {
        Ok(code) => std::process::exit(code),
        Err(msg) => {
            eprintln!("spume: {msg}");
            std::process::exit(2);
        }
    }
}

fn scenes() -> Result<i32, String> {
    for p in presets::LIST {
        println!("{:<18}{}", p.name, p.summary);
    }
    println!(
        "\nrun one: spume run <name> --preview --out out/<name>   (sizes: tiny, preview, paper)"
    );
    Ok(0)
}

fn e2s(e: Error) -> String {
    e.message
}

/// `spume::io::write_atomic` with the error as the command prints it.
fn atomic(path: &Path, write: impl FnOnce(&Path) -> spume::Result<()>) -> Result<(), String> {
    spume::io::write_atomic(path, write).map_err(e2s)
}

struct Outputs {
    png: bool,
    ply: bool,
    maps: bool,
    /// Also the water's PLY (not for `foam`: the water is the host's).
    water_ply: bool,
}

fn run(a: RunArgs) -> Result<i32, String> {
    let RunArgs {
        scene: what,
        size,
        frames,
        fps,
        out,
        png,
        ply,
        maps,
        compare,
        color,
        threads,
        viewport,
        no_animation,
        checkpoint_every,
        resume,
    } = a;
    if let Some(dir) = resume {
        return resume_run(&dir, threads);
    }
    let what = what.expect("clap requires a scene without --resume");
    let size_given = size.name();
    let scene = Scene::load(&what).map_err(e2s)?;
    // --preview is the default where the scene defines it.
    // --size base runs the scene's own values.
    let size = match size_given.as_deref() {
        Some("base") => None,
        Some(_) => size_given,
        None => scene
            .sizes()
            .contains(&"preview")
            .then(|| "preview".to_string()),
    };
    let mut scene_built = scene
        .build_with(size.as_deref(), threads, compare)
        .map_err(e2s)?;
    if let Some(vp) = viewport {
        let cam = scene_built.camera.as_ref().ok_or_else(|| {
            format!(
                "{}: --viewport needs a scene with a [camera] table",
                scene.name()
            )
        })?;
        let cam = with_viewport(cam, vp).map_err(|e| format!("--viewport: {}", e.message))?;
        scene_built.sim.set_camera(cam);
        scene_built.camera = Some(cam);
    }
    let mut run = scene_built.run.clone();
    // Flags choose exactly what to write; without any, the scene's [output] table does.
    let outputs = if png || ply || maps {
        Outputs {
            png,
            ply,
            maps,
            water_ply: ply,
        }
    } else {
        Outputs {
            png: run.png,
            ply: run.ply,
            maps: run.maps,
            water_ply: run.ply,
        }
    };
    let compare = compare || run.compare;
    if let Some(f) = frames {
        run.frames = f;
    }
    if let Some(f) = fps {
        if !(f.is_finite() && f > 0.0) {
            return Err(format!("--fps must be > 0, got {f}"));
        }
        run.fps = f;
    }
    run.check_frames()?;
    // --compare draws the two sets white and red unless a colour mode is chosen.
    let mode: ColorMode = match color {
        Some(c) => c.into(),
        None if compare && run.color == "plain" => ColorMode::Comparison,
        None => run.color.parse().map_err(e2s)?,
    };
    if (outputs.png || outputs.maps) && scene_built.camera.is_none() {
        return Err(format!(
            "{}: images and screen maps need a camera: add a [camera] table, or write particles only with --ply",
            scene.name()
        ));
    }
    let out = out
        .or_else(|| run.out_dir.clone().map(PathBuf::from))
        .unwrap_or_else(|| PathBuf::from(format!("out/{}", scene.name())));
    std::fs::create_dir_all(&out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    if outputs.maps {
        std::fs::create_dir_all(out.join("maps"))
            .map_err(|e| format!("cannot create {}/maps: {e}", out.display()))?;
    }
    std::fs::write(out.join("scene.toml"), scene.source())
        .map_err(|e| format!("cannot write {}/scene.toml: {e}", out.display()))?;

    let sim = &mut scene_built.sim;
    let (steps_per_frame, dt) = run.steps_per_frame();
    eprintln!(
        "{}: size {}, grid {:?}, {} water particles, {} frames of {} steps (dt {:.4} s), {} workers -> {}",
        scene.name(),
        size.as_deref().unwrap_or("base"),
        sim.resolution(),
        sim.water_count(),
        run.frames,
        steps_per_frame,
        dt,
        sim.worker_count(),
        out.display()
    );
    // A checkpoint of an earlier run here is not this run's.
    for f in [resume::CHECKPOINT, resume::SETTINGS] {
        let _ = std::fs::remove_file(out.join(f));
    }
    if let Some(k) = checkpoint_every {
        resume::Settings {
            scene: scene.name().to_string(),
            frames: run.frames,
            fps: run.fps,
            steps_per_frame,
            dt,
            png: outputs.png,
            ply: outputs.ply,
            maps: outputs.maps,
            water_ply: outputs.water_ply,
            color: mode.name().to_string(),
            animation: !no_animation,
            compare,
            checkpoint_every: k,
        }
        .write(&out)?;
    }
    let frames = Frames {
        out: &out,
        count: run.frames,
        fps: run.fps,
        outputs,
        mode,
        animation: !no_animation,
        compare,
        first: 1,
        checkpoint_every,
    };
    frame_loop(sim, &frames, |sim, _| {
        (0..steps_per_frame)
            .map(|_| sim.step(dt).copied().map_err(e2s))
            .collect()
    })
}

/// `spume run --resume DIR`: the run's settings from DIR/resume.toml, the simulation from its
/// checkpoint (on `threads` workers if given), then the frames after it.
fn resume_run(dir: &Path, threads: Option<u32>) -> Result<i32, String> {
    let s = resume::Settings::read(dir)?;
    let ckp = resume::checkpoint_path(dir);
    if !ckp.exists() {
        return Err(format!(
            "--resume: no checkpoint in {} yet (the run stopped before frame {}): run it again",
            dir.display(),
            s.checkpoint_every
        ));
    }
    let mut sim = Simulation::load(&ckp).map_err(e2s)?;
    if let Some(t) = threads {
        sim.set_worker_count(t).map_err(e2s)?;
    }
    let step = sim.stats().step;
    let done = (step / s.steps_per_frame as u64) as u32;
    if step % s.steps_per_frame as u64 != 0 || done > s.frames {
        return Err(format!(
            "--resume: {} is at step {step}, not the end of a frame of {} ({} steps of {} frames)",
            ckp.display(),
            dir.join(resume::SETTINGS).display(),
            s.steps_per_frame,
            s.frames
        ));
    }
    if done == s.frames {
        eprintln!(
            "{}: the checkpoint is at the last frame ({done}): nothing left to run",
            s.scene
        );
        return Ok(0);
    }
    if s.maps {
        std::fs::create_dir_all(dir.join("maps"))
            .map_err(|e| format!("cannot create {}/maps: {e}", dir.display()))?;
    }
    let mode: ColorMode = s.color.parse().map_err(e2s)?;
    eprintln!(
        "{}: resumed at frame {done} of {} (step {step}, {} water particles), {} workers -> {}",
        s.scene,
        s.frames,
        sim.water_count(),
        sim.worker_count(),
        dir.display()
    );
    let frames = Frames {
        out: dir,
        count: s.frames,
        fps: s.fps,
        outputs: Outputs {
            png: s.png,
            ply: s.ply,
            maps: s.maps,
            water_ply: s.water_ply,
        },
        mode,
        animation: s.animation,
        compare: s.compare,
        first: done + 1,
        checkpoint_every: Some(s.checkpoint_every),
    };
    let (n, dt) = (s.steps_per_frame, s.dt);
    frame_loop(&mut sim, &frames, |sim, _| {
        (0..n).map(|_| sim.step(dt).copied().map_err(e2s)).collect()
    })
}

/// What a run of frames writes.
struct Frames<'a> {
    out: &'a Path,
    count: u32,
    fps: f32,
    outputs: Outputs,
    mode: ColorMode,
    animation: bool,
    compare: bool,
    /// The first frame to run (after `first - 1` frames written by an earlier run).
    first: u32,
    /// Save `out/checkpoint.spumeckp` after every K-th frame and when stopped.
    checkpoint_every: Option<u32>,
}

/// Runs `f.count` frames (`advance` steps the simulation through one), writing each frame's files,
/// stats.jsonl and the animation; Ctrl-C finishes the frame and stops (exit code 130).
fn frame_loop(
    sim: &mut Simulation,
    f: &Frames,
    mut advance: impl FnMut(&mut Simulation, u32) -> Result<Vec<StepStats>, String>,
) -> Result<i32, String> {
    let (out, outputs, mode) = (f.out, &f.outputs, f.mode);
    let run = f;
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        // A second Ctrl-C stops at once.
        let _ = ctrlc::set_handler(move || {
            if stop.swap(true, Ordering::SeqCst) {
                std::process::exit(130);
            }
        });
    }

    // A resumed run keeps the lines of the frames before it.
    if run.first > 1 {
        resume::trim_stats(out, run.first - 1)?;
    }
    let mut stats_file = std::fs::OpenOptions::new()
        .create(true)
        .append(run.first > 1)
        .write(true)
        .truncate(run.first == 1)
        .open(out.join("stats.jsonl"))
        .map_err(|e| format!("cannot write {}/stats.jsonl: {e}", out.display()))?;
    let tty = std::io::stderr().is_terminal();
    let bar = if tty {
        let b = ProgressBar::new(run.count as u64);
        b.set_style(
            ProgressStyle::with_template(
                "{elapsed_precise} [{bar:30}] frame {pos}/{len}  ETA {eta}  {msg}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        b
    } else {
        ProgressBar::hidden()
    };
    let t_run = Instant::now();
    let mut written = run.first - 1;
    // The measures of the last second of frames, for the table of a --compare run.
    let keep = (run.fps.round() as usize).max(1);
    let mut recent: std::collections::VecDeque<(FoamMetrics, Option<FoamMetrics>)> =
        Default::default();
    // The APNG is encoded frame by frame into animation.png.tmp and renamed after the loop (after
    // Ctrl-C with the frames written so far; an error drops it and removes the .tmp).
    let mut anim = (outputs.png && f.animation)
        .then(|| Animation::new(&out.join("animation.png"), run.count, run.fps))
        .transpose()
        .map_err(e2s)?;
    if let Some(a) = anim.as_mut() {
        let name = if run.compare { "compare" } else { "frame" };
        resume::replay_frames(a, out, name, run.first - 1)?;
    }
    let save = |sim: &Simulation| -> Result<(), String> {
        sim.save(resume::checkpoint_path(out)).map_err(e2s)
    };
    if run.first > 1 {
        bar.set_position(run.first as u64 - 1);
    }
    for frame in run.first..=run.count {
        let t_frame = Instant::now();
        let steps = advance(sim, frame)?;
        write_frame(sim, out, frame, outputs, mode, anim.as_mut())?;
        let wall = t_frame.elapsed().as_secs_f64();
        // Measured once a frame, on demand (the same as FoamParams::metrics would give).
        let measured = sim.foam_metrics();
        if recent.len() == keep {
            recent.pop_front();
        }
        recent.push_back(measured);
        writeln!(
            stats_file,
            "{}",
            stats_line(sim, frame, &steps, wall, &measured)
        )
        .and_then(|_| stats_file.flush())
        .map_err(|e| format!("cannot write stats.jsonl: {e}"))?;
        written = frame;
        // After the frame's files: a checkpoint at frame f means frames 1..=f are complete.
        let stopping = stop.load(Ordering::SeqCst);
        if let Some(k) = run.checkpoint_every {
            if frame % k == 0 || (stopping && frame < run.count) {
                save(sim)?;
            }
        }
        let msg = format!(
            "water {}  foam {}  {:.2} s/frame",
            sim.water_count(),
            sim.foam().len(),
            wall
        );
        if tty {
            bar.set_position(frame as u64);
            bar.set_message(msg);
        } else if frame == run.count || frame % (run.count / 10).max(1) == 0 {
            let done = (frame + 1 - run.first) as f64;
            let left = t_run.elapsed().as_secs_f64() / done * (run.count - frame) as f64;
            eprintln!("frame {frame}/{}  {msg}  ETA {left:.0} s", run.count);
        }
        if stopping {
            break;
        }
    }
    if let Some(a) = anim {
        a.finish().map_err(e2s)?;
    }
    bar.finish_and_clear();
    let total = t_run.elapsed().as_secs_f64();
    // Frames run by this process (a resumed run starts after its checkpoint).
    let ran = (written + 1).saturating_sub(run.first);
    eprintln!(
        "{} frames in {:.1} s ({:.2} s/frame), peak RSS {:.0} MB, {} foam particles at the end",
        ran,
        total,
        total / ran.max(1) as f64,
        spume::stats::peak_rss_mb(),
        sim.foam().len()
    );
    if f.compare {
        print_measures(&recent, run.fps);
    }
    if written < run.count {
        eprintln!(
            "interrupted: frames 1..={written} are complete in {}",
            out.display()
        );
        if run.checkpoint_every.is_some() {
            eprintln!("continue with: spume run --resume {}", out.display());
        }
        return Ok(130);
    }
    Ok(0)
}

/// `--viewport WxH` (clap names the flag in its error).
fn viewport_arg(v: &str) -> Result<[u32; 2], String> {
    let bad = || format!("cannot read `{v}` as WIDTHxHEIGHT in pixels, e.g. 800x600");
    let (w, h) = v.split_once(['x', 'X']).ok_or_else(bad)?;
    let (w, h) = (
        w.trim().parse().map_err(|_| bad())?,
        h.trim().parse().map_err(|_| bad())?,
    );
    if w == 0 || h == 0 {
        return Err(bad());
    }
    Ok([w, h])
}

fn write_frame(
    sim: &Simulation,
    out: &Path,
    frame: u32,
    o: &Outputs,
    mode: ColorMode,
    anim: Option<&mut Animation>,
) -> Result<(), String> {
    let water = sim.water();
    if o.water_ply {
        let omega = sim.water_angular_velocities();
        let speeds: Vec<f32> = omega.iter().map(|w| w.norm()).collect();
        // The PLY writer goes through a .tmp file and a rename itself.
        spume::io::ply::write_water_ply(
            &out.join(format!("water_{frame:04}.ply")),
            water.positions,
            water.velocities,
            &speeds,
            water.ids,
        )
        .map_err(e2s)?;
    }
    if o.ply {
        spume::io::ply::write_foam_ply(&out.join(format!("foam_{frame:04}.ply")), sim.foam())
            .map_err(e2s)?;
        if let Some(b) = sim.baseline_foam() {
            spume::io::ply::write_foam_ply(&out.join(format!("foam_baseline_{frame:04}.ply")), b)
                .map_err(e2s)?;
        }
    }
    if o.png {
        if let Some(cam) = sim.camera() {
            // Water within 2 particle radii in front of foam does not hide it.
            // Fig. 14's colours: red at the 90th percentile of this frame's foam angular speeds
            // (the method exaggerates omega; a fixed scale saturates), at least the default.
            let mut base = FrameStyle {
                surface_depth: 2.0 * water.particle_radius,
                ..Default::default()
            };
            if mode == ColorMode::AngularSpeed {
                let mut speeds: Vec<f32> = sim.foam().angular_speed.clone();
                speeds.retain(|s| s.is_finite());
                let k = speeds.len() * 9 / 10;
                if k < speeds.len() {
                    let p90 = *speeds.select_nth_unstable_by(k, f32::total_cmp).1;
                    base.angular_scale = p90.max(base.angular_scale);
                }
            }
            let style = FrameStyle { mode, ..base };
            let img = render_frame(
                cam,
                water.positions,
                sim.foam(),
                sim.baseline_foam(),
                &style,
            );
            atomic(&out.join(format!("frame_{frame:04}.png")), |p| {
                img.write_png(p)
            })?;
            if let Some(b) = sim.baseline_foam() {
                // Fig. 10-13 (a) | (b): the same frame with and without the method.
                let plain = FrameStyle {
                    mode: if mode == ColorMode::Comparison {
                        ColorMode::Plain
                    } else {
                        mode
                    },
                    ..base
                };
                // Outside comparison mode the frame above is already the left half.
                let with = (mode == ColorMode::Comparison)
                    .then(|| render_frame(cam, water.positions, sim.foam(), None, &plain));
                let without = render_frame(cam, water.positions, b, None, &plain);
                let both = Image::side_by_side(with.as_ref().unwrap_or(&img), &without, 4);
                atomic(&out.join(format!("compare_{frame:04}.png")), |p| {
                    both.write_png(p)
                })?;
                if let Some(a) = anim {
                    a.add(&both).map_err(e2s)?;
                }
            } else if let Some(a) = anim {
                a.add(&img).map_err(e2s)?;
            }
        }
    }
    if o.maps {
        if let Some(maps) = sim.screen_maps() {
            for (kind, name) in [
                (MapKind::Depth, "depth"),
                (MapKind::Acceleration, "acceleration"),
                (MapKind::Curvature, "curvature"),
                (MapKind::Candidates, "candidates"),
            ] {
                atomic(&out.join(format!("maps/{name}_{frame:04}.png")), |p| {
                    spume::render::write_map_png(maps, kind, p)
                })?;
            }
        }
    }
    Ok(())
}

/// A number for JSON: finite values as they are, NaN and infinities as null.
fn num(v: f32) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        "null".into()
    }
}

fn list(v: &[u32]) -> String {
    let s: Vec<String> = v.iter().map(|c| c.to_string()).collect();
    format!("[{}]", s.join(","))
}

/// The measures of one set as a JSON object (undefined ones null).
fn metrics_json(m: &FoamMetrics) -> String {
    format!(
        concat!(
            "{{\"count\":{},\"by_kind\":{},\"visible\":{},\"clark_evans_points\":{},",
            "\"water_area_px\":{},\"clark_evans_r\":{},\"slip_rms\":{},\"spread\":{},",
            "\"sectors\":{},\"sector_ratio\":{}}}"
        ),
        m.count,
        list(&m.by_kind),
        m.visible,
        m.clark_evans_points,
        num(m.water_area_px),
        num(m.clark_evans_r),
        num(m.slip_rms),
        num(m.spread),
        list(&m.sectors),
        num(m.sector_ratio),
    )
}

/// Both sets' measures averaged over the frames kept (finite values only), side by side.
fn print_measures(
    recent: &std::collections::VecDeque<(FoamMetrics, Option<FoamMetrics>)>,
    fps: f32,
) {
    if recent.is_empty() || recent.iter().all(|(_, b)| b.is_none()) {
        return;
    }
    // The mean of the frames where the measure is finite; "(k/n)" when some were not.
    let mean = |f: &dyn Fn(&FoamMetrics) -> f32, digits: usize, base: bool| -> String {
        let all: Vec<f64> = recent
            .iter()
            .filter_map(|(m, b)| if base { b.as_ref() } else { Some(m) })
            .map(|m| f(m) as f64)
            .collect();
        let vals: Vec<f64> = all.iter().copied().filter(|v| v.is_finite()).collect();
        if vals.is_empty() {
            return "n/a".into();
        }
        let m = vals.iter().sum::<f64>() / vals.len() as f64;
        if vals.len() < all.len() {
            format!("{m:.digits$} ({}/{})", vals.len(), all.len())
        } else {
            format!("{m:.digits$}")
        }
    };
    eprintln!(
        "foam measures, mean of the last {} frames ({:.2} s; (k/n): finite in k of n frames):",
        recent.len(),
        recent.len() as f32 / fps
    );
    eprintln!("  {:<40}{:>22} | {:<22}", "", "with the method", "baseline");
    type Measure<'a> = &'a dyn Fn(&FoamMetrics) -> f32;
    let rows: [(&str, usize, Measure); 6] = [
        ("foam particles", 0, &|m| m.count as f32),
        ("visible", 0, &|m| m.visible as f32),
        ("Clark-Evans R (1 random, < 1 clumped)", 3, &|m| {
            m.clark_evans_r
        }),
        ("slip RMS vs the water (m/s)", 3, &|m| m.slip_rms),
        ("spread, RMS from centroid (m)", 3, &|m| m.spread),
        ("sector max / min about the axis", 2, &|m| m.sector_ratio),
    ];
    for (name, digits, f) in rows {
        eprintln!(
            "  {name:<40}{:>22} | {:<22}",
            mean(f, digits, false),
            mean(f, digits, true)
        );
    }
}

fn stats_line(
    sim: &Simulation,
    frame: u32,
    steps: &[StepStats],
    wall_s: f64,
    measured: &(FoamMetrics, Option<FoamMetrics>),
) -> String {
    let last = steps.last().copied().unwrap_or_default();
    let sum = |f: &dyn Fn(&StepStats) -> f32| steps.iter().map(f).sum::<f32>();
    let f = &last.foam;
    format!(
        concat!(
            "{{\"frame\":{},\"time\":{:.6},\"steps\":{},\"wall_s\":{:.4},\"water\":{},\"foam\":{},",
            "\"foam_baseline\":{},\"by_kind\":[{},{},{},{}],\"spawned\":{},\"dissolved\":{},",
            "\"recycled\":{},",
            "\"step_ms\":{:.3},\"water_ms\":{:.3},\"angular_ms\":{:.3},\"max_substeps\":{},",
            "\"max_pressure_iterations\":{},\"max_cfl\":{:.3},\"max_speed\":{:.4},",
            "\"metrics\":{}{}}}"
        ),
        frame,
        sim.time(),
        last.step,
        wall_s,
        sim.water_count(),
        sim.foam().len(),
        sim.baseline_foam().map_or(0, |b| b.len()),
        f.by_kind[0],
        f.by_kind[1],
        f.by_kind[2],
        f.by_kind[3],
        steps.iter().map(|s| s.foam.spawned as u64).sum::<u64>(),
        steps.iter().map(|s| s.foam.dissolved as u64).sum::<u64>(),
        steps.iter().map(|s| s.foam.recycled as u64).sum::<u64>(),
        sum(&|s| s.total_ms),
        sum(&|s| s.water.timings.total_ms),
        sum(&|s| s.foam.timings.angular_ms),
        steps.iter().map(|s| s.water.substeps).max().unwrap_or(0),
        steps
            .iter()
            .map(|s| s.water.pressure_iterations)
            .max()
            .unwrap_or(0),
        steps.iter().map(|s| s.water.cfl).fold(0.0f32, f32::max),
        steps
            .iter()
            .map(|s| s.water.max_speed)
            .fold(0.0f32, f32::max),
        metrics_json(&measured.0),
        measured.1.as_ref().map_or(String::new(), |b| format!(
            ",\"metrics_baseline\":{}",
            metrics_json(b)
        )),
    )
}

/// A JSON number (null when not finite).
fn jnum(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        "null".into()
    }
}

/// Seconds in JSON, to the microsecond.
fn jsec(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.6}")
    } else {
        "null".into()
    }
}

fn precon_name(p: PressurePreconditioner) -> &'static str {
    match p {
        PressurePreconditioner::Multigrid => "multigrid",
        PressurePreconditioner::Mic0 => "mic0",
    }
}

/// Lets the next `peak_rss_mb` measure from now (Linux: resets VmHWM; elsewhere a no-op).
fn reset_peak_rss() {
    let _ = std::fs::write("/proc/self/clear_refs", "5");
}

/// One configuration's timings: steps (all), wall seconds per step, and what it ran.
struct BenchRun<'a> {
    preset: &'a str,
    size: String,
    grid: [usize; 3],
    workers: u32,
    preconditioner: Option<PressurePreconditioner>,
    dt: f32,
    rows: Vec<StepStats>,
    walls: Vec<f64>,
    /// Extra per-step seconds to report (name, seconds per step).
    extra: Vec<(&'static str, Vec<f64>)>,
    particles: usize,
    foam: usize,
    peak_rss_mb: f64,
    /// The foam kernels' build these steps ran (`spume::simd::vector_unit`).
    vector_unit: &'static str,
}

impl BenchRun<'_> {
    /// `spume bench --json`: one line.
    fn json(&self) -> String {
        use spume::stats::{median, stage_medians, STAGE_KEYS};
        let timed = &self.rows[5..];
        let stages: Vec<String> = stage_medians(timed)
            .into_iter()
            .zip(STAGE_KEYS)
            .map(|((_, ms), key)| format!("\"{key}\":{}", jsec(ms / 1e3)))
            .chain(
                self.extra
                    .iter()
                    .map(|(k, v)| format!("\"{k}\":{}", jsec(median(v[5..].to_vec())))),
            )
            .collect();
        let its: Vec<f64> = timed
            .iter()
            .map(|s| s.water.pressure_iterations as f64)
            .collect();
        format!(
            "{{\"preset\":\"{}\",\"size\":\"{}\",\"grid\":[{},{},{}],\"workers\":{},\"preconditioner\":{},\"dt\":{},\"steps\":{},\"timed_steps\":{},\"median_s_per_step\":{},\"stages_s\":{{{}}},\"pressure_iterations\":{},\"pressure_iterations_max\":{},\"particles\":{},\"foam\":{},\"peak_rss_mb\":{},\"vector_unit\":\"{}\"}}",
            self.preset,
            self.size,
            self.grid[0],
            self.grid[1],
            self.grid[2],
            self.workers,
            self.preconditioner
                .map_or("null".into(), |p| format!("\"{}\"", precon_name(p))),
            self.dt,
            self.rows.len(),
            timed.len(),
            jsec(median(self.walls[5..].to_vec())),
            stages.join(","),
            jnum(median(its.clone())),
            its.iter().fold(0.0f64, |m, &v| m.max(v)),
            self.particles,
            self.foam,
            jnum((self.peak_rss_mb * 10.0).round() / 10.0),
            self.vector_unit,
        )
    }

    /// The human-readable table.
    fn print(&self) {
        use spume::stats::{median, stage_medians};
        let timed = &self.rows[5..];
        println!(
            "  median s/step            {:.4}",
            median(self.walls[5..].to_vec())
        );
        for (stage, ms) in stage_medians(timed) {
            println!("  {stage:<25}{:.4}", ms / 1e3);
        }
        for (k, v) in &self.extra {
            println!("  {k:<25}{:.4}", median(v[5..].to_vec()));
        }
        println!(
            "  pressure iterations      {} (median a step, {})",
            median(
                timed
                    .iter()
                    .map(|s| s.water.pressure_iterations as f64)
                    .collect()
            ),
            self.preconditioner.map_or("no solve", precon_name)
        );
        println!(
            "  foam particles at the end {}, peak RSS {:.0} MB\n",
            self.foam, self.peak_rss_mb
        );
    }
}

/// Puts the foam kernels back on the CPU's build when dropped (also on an early error return).
struct AutoBuild;

impl Drop for AutoBuild {
    fn drop(&mut self) {
        spume::simd::set_baseline(false);
    }
}

fn bench(a: BenchArgs) -> Result<i32, String> {
    let _auto = AutoBuild;
    let steps = a.steps;
    if a.threads.is_empty() {
        return Err("--threads needs at least one worker count".into());
    }
    if a.host_water {
        if a.vector_unit.len() != 1 {
            return Err("--host-water times one --vector-unit (auto or baseline)".into());
        }
        spume::simd::set_baseline(a.vector_unit[0] == VectorUnit::Baseline);
        return host_bench(steps, &a.threads, a.particles, a.viewport, a.json);
    }
    let preset = a.preset;
    // --size base: the preset's own values. DB128 runs at its base size unless it is the preset
    // and a size is given.
    // --preview is the default where the preset defines it.
    let asked = a.size.name();
    let size = match asked.as_deref() {
        Some("base") => None,
        Some(_) => asked.clone(),
        None => Scene::load(&preset)
            .map_err(e2s)?
            .sizes()
            .contains(&"preview")
            .then(|| "preview".to_string()),
    };
    if steps < 10 {
        return Err("--steps must be at least 10 (the first 5 are not timed)".into());
    }
    if steps > 100_000 {
        return Err("--steps must be at most 100000".into());
    }
    let mut runs = vec![(
        "db128",
        if preset == "db128" {
            asked.filter(|s| s != "base")
        } else {
            None
        },
    )];
    if preset != "db128" {
        if a.preset_only {
            runs.clear();
        }
        runs.push((preset.as_str(), size));
    }
    let precons: Vec<Option<PressurePreconditioner>> = if a.preconditioner.is_empty() {
        vec![None]
    } else {
        a.preconditioner.iter().map(|&p| Some(p.into())).collect()
    };
    // Configurations (workers, baseline build): timed one after another, or with --alternate
    // side by side in one group.
    let configs: Vec<(u32, bool)> = a
        .threads
        .iter()
        .flat_map(|&t| {
            a.vector_unit
                .iter()
                .map(move |&u| (t, u == VectorUnit::Baseline))
        })
        .collect();
    let groups: Vec<Vec<(u32, bool)>> = if a.alternate {
        vec![configs]
    } else {
        configs.into_iter().map(|c| vec![c]).collect()
    };
    for (name, sz) in &runs {
        for group in &groups {
            for &pre in &precons {
                bench_group(name, sz.as_deref(), pre, group, steps, a.json)?;
            }
        }
    }
    Ok(0)
}

/// Times `group`'s configurations (workers, baseline build) of one preset, side by side when there
/// are several: a simulation each, a step of each in turn.
fn bench_group(
    name: &str,
    sz: Option<&str>,
    pre: Option<PressurePreconditioner>,
    group: &[(u32, bool)],
    steps: usize,
    json: bool,
) -> Result<(), String> {
    reset_peak_rss();
    let mut sims = Vec::with_capacity(group.len());
    for &(threads, _) in group {
        let mut scene = Scene::load(name).map_err(e2s)?;
        if let Some(p) = pre {
            scene.set_pressure_preconditioner(p);
        }
        let built = scene.build_with(sz, Some(threads), false).map_err(e2s)?;
        sims.push((
            built.sim,
            built.run.dt,
            Vec::with_capacity(steps),
            Vec::with_capacity(steps),
        ));
    }
    if !json {
        let (sim, dt, ..) = &sims[0];
        println!(
            "{name} ({}): grid {:?}, {} water particles, {} preconditioner, dt {dt} s, {steps} steps{}",
            sz.unwrap_or("base"),
            sim.resolution(),
            sim.water_count(),
            precon_name(sim.desc().pressure_preconditioner),
            match group {
                [(t, base)] => format!(
                    ", {t} workers, {} build",
                    if *base { "baseline" } else { spume::simd::vector_unit() }
                ),
                _ => ", configurations side by side".to_string(),
            },
        );
    }
    for _ in 0..steps {
        for (&(_, base), (sim, dt, rows, walls)) in group.iter().zip(&mut sims) {
            spume::simd::set_baseline(base);
            let t = Instant::now();
            let st = *sim.step(*dt).map_err(e2s)?;
            walls.push(t.elapsed().as_secs_f64());
            rows.push(st);
        }
    }
    let peak_rss_mb = spume::stats::peak_rss_mb();
    for (&(_, base), (sim, dt, rows, walls)) in group.iter().zip(sims) {
        spume::simd::set_baseline(base);
        let run = BenchRun {
            preset: name,
            size: sz.unwrap_or("base").to_string(),
            grid: sim.resolution(),
            workers: sim.worker_count() as u32,
            preconditioner: Some(sim.desc().pressure_preconditioner),
            dt,
            particles: sim.water_count(),
            foam: sim.foam().len(),
            rows,
            walls,
            extra: Vec::new(),
            peak_rss_mb,
            vector_unit: spume::simd::vector_unit(),
        };
        spume::simd::set_baseline(false);
        if json {
            println!("{}", run.json());
        } else {
            if group.len() > 1 {
                println!("  {} workers, {} build:", run.workers, run.vector_unit);
            }
            run.print();
        }
    }
    Ok(())
}

/// `spume bench --host-water`: the foam pipeline alone on host-fed water (Eq. 17's wave in 3D).
fn host_bench(
    steps: usize,
    threads: &[u32],
    n: usize,
    viewport: Option<[u32; 2]>,
    json: bool,
) -> Result<i32, String> {
    use spume::math::camera::{look_at, Camera};
    use spume::validation::WaveTank;
    use spume::{SimDesc, WaterInput, WaterSource};
    let viewports = match viewport {
        Some(v) => vec![v],
        None => vec![[400, 300], [800, 600]],
    };
    if !(10..=100_000).contains(&steps) {
        return Err("--steps must be in [10, 100000] (the first 5 are not timed)".into());
    }
    if !(1000..=16_000_000).contains(&n) {
        return Err("--particles must be in [1000, 16000000]".into());
    }
    let tank = WaveTank::demo();
    let dt = 1.0 / 60.0;
    for &threads in threads {
        for &vp in &viewports {
            reset_peak_rss();
            let mut sim = Simulation::new(SimDesc {
                domain_max: [2.0, 0.5, 1.0],
                cell_size: 1.0 / 32.0,
                worker_count: threads,
                water_source: WaterSource::Host,
                max_water_particles: n as u32 * 2,
                ..Default::default()
            })
            .map_err(e2s)?;
            let cam = look_at(
                [1.0, 0.9, 2.4].into(),
                [1.0, 0.15, 0.5].into(),
                spume::math::Vec3::y(),
                45f32.to_radians(),
                0.05,
                10.0,
                vp,
            )
            .and_then(Camera::new)
            .map_err(e2s)?;
            sim.set_camera(cam);
            let (x, _) = tank.particles(n, 0.0);
            let ids: Vec<u64> = (0..x.len() as u64).collect();
            if !json {
                println!(
                    "host water: {} particles (Eq. 17 wave, 2 x 0.25 x 1 m), grid {:?}, camera {}x{}, {} workers, {} build, dt {dt:.4} s, {steps} steps",
                    x.len(),
                    sim.resolution(),
                    vp[0],
                    vp[1],
                    sim.worker_count(),
                    spume::simd::vector_unit()
                );
            }
            let mut rows = Vec::with_capacity(steps);
            let mut walls = Vec::with_capacity(steps);
            let mut feeds = Vec::with_capacity(steps);
            for i in 0..steps {
                let (x, v) = tank.particles(n, (i + 1) as f32 * dt);
                let t = Instant::now();
                sim.set_water_particles(&WaterInput {
                    positions: &x,
                    velocities: &v,
                    ids: Some(&ids),
                    ..Default::default()
                })
                .map_err(e2s)?;
                let fed = t.elapsed().as_secs_f64();
                rows.push(*sim.step(dt).map_err(e2s)?);
                walls.push(t.elapsed().as_secs_f64());
                feeds.push(fed);
            }
            let run = BenchRun {
                preset: "host-water",
                size: format!("{}x{}", vp[0], vp[1]),
                grid: sim.resolution(),
                workers: sim.worker_count() as u32,
                preconditioner: None,
                dt,
                particles: x.len(),
                foam: sim.foam().len(),
                rows,
                walls,
                extra: vec![("set_water_particles", feeds)],
                peak_rss_mb: spume::stats::peak_rss_mb(),
                vector_unit: spume::simd::vector_unit(),
            };
            if json {
                println!("{}", run.json());
            } else {
                run.print();
            }
        }
    }
    Ok(0)
}

/// A point `X,Y,Z` (clap names the flag in its error).
fn point_arg(v: &str) -> Result<Vec3, String> {
    let p: Vec<f32> = v
        .split(',')
        .map(|c| c.trim().parse::<f32>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("cannot read `{v}` as X,Y,Z (metres), e.g. 0.5,1.2,2"))?;
    if p.len() != 3 || !p.iter().all(|c| c.is_finite()) {
        return Err(format!("need three finite numbers X,Y,Z, got `{v}`"));
    }
    Ok(Vec3::new(p[0], p[1], p[2]))
}

/// Twice the particle spacing (8 particles a cell): the spacing from the volume the particles
/// occupy, measured on a grid of the current guess (twice refined).
fn cell_size_of(x: &[spume::math::Vec3], lo: [f32; 3], hi: [f32; 3]) -> f32 {
    let vol: f32 = (0..3).map(|a| (hi[a] - lo[a]).max(1e-3)).product();
    let mut s = (vol / x.len().max(1) as f32).cbrt();
    for _ in 0..2 {
        let mut occ = std::collections::HashSet::new();
        for p in x {
            occ.insert([0, 1, 2].map(|a| ((p[a] - lo[a]) / s).floor() as i64));
        }
        s = (occ.len() as f32 * s.powi(3) / x.len().max(1) as f32).cbrt();
    }
    2.0 * s
}

/// `spume foam`: foam on a water cache read frame by frame (host-fed water).
fn foam(a: FoamArgs) -> Result<i32, String> {
    use spume::io::ply::{cache_frames, read_water_ply, WaterPoints};
    use spume::math::camera::{look_at, Camera};
    use spume::{SimDesc, WaterInput, WaterSource};
    let FoamArgs {
        cache,
        fps,
        scene: scene_path,
        eye,
        target,
        fov,
        viewport,
        cell_size: cell,
        radius,
        frames: max_frames,
        out,
        png,
        ply,
        compare,
        color,
        threads,
        no_animation,
    } = a;
    if !(fps.is_finite() && fps > 0.0 && fps <= 10_000.0) {
        return Err(format!("--fps must be in (0, 10000], got {fps}"));
    }
    if let Some(c) = cell {
        if !(c.is_finite() && c > 0.0) {
            return Err(format!("--cell-size must be > 0 m, got {c}"));
        }
    }
    if scene_path.is_none() && (eye.is_none() || target.is_none()) {
        return Err(
            "foam needs a camera: --scene FILE with a [camera] table, or --eye X,Y,Z and --target X,Y,Z"
                .into(),
        );
    }
    let mut files = cache_frames(&cache).map_err(e2s)?;
    if let Some(n) = max_frames {
        if n == 0 {
            return Err("--frames must be at least 1".into());
        }
        files.truncate(n as usize);
    }
    let first = read_water_ply(&files[0]).map_err(e2s)?;
    if first.positions.is_empty() {
        return Err(format!(
            "{}: no particles in the first frame",
            files[0].display()
        ));
    }

    // The description and camera: from the scene, else from the cache.
    let (mut desc, scene_cam) = match &scene_path {
        Some(p) => {
            let built = Scene::load(p)
                .and_then(|s| s.build_with(None, threads, compare))
                .map_err(e2s)?;
            (built.sim.desc().clone(), built.camera)
        }
        None => {
            let last = if files.len() > 1 {
                read_water_ply(files.last().expect("non-empty")).map_err(e2s)?
            } else {
                WaterPoints {
                    positions: Vec::new(),
                    velocities: Vec::new(),
                    ids: None,
                }
            };
            let (mut lo, mut hi) = ([f32::MAX; 3], [f32::MIN; 3]);
            for p in first.positions.iter().chain(&last.positions) {
                for a in 0..3 {
                    lo[a] = lo[a].min(p[a]);
                    hi[a] = hi[a].max(p[a]);
                }
            }
            let dx = cell.unwrap_or_else(|| cell_size_of(&first.positions, lo, hi));
            // Room for the water to move and splash: a quarter of the extent around, half above.
            let ext = [0, 1, 2].map(|a| (hi[a] - lo[a]).max(4.0 * dx));
            let mut d = SimDesc {
                cell_size: dx,
                ..Default::default()
            };
            for a in 0..3 {
                let up = if a == 1 { 0.5 } else { 0.25 };
                let down = if a == 1 { 0.0 } else { 0.25 };
                d.domain_min[a] = lo[a] - down * ext[a] - 2.0 * dx;
                d.domain_max[a] = hi[a] + up * ext[a] + 2.0 * dx;
            }
            if let Some(t) = threads {
                d.worker_count = t;
            }
            (d, None)
        }
    };
    if let (Some(c), Some(_)) = (cell, &scene_path) {
        desc.cell_size = c;
    }
    desc.water_source = WaterSource::Host;
    desc.max_dt = desc.max_dt.max(1.0 / fps);
    desc.foam.compare_baseline |= compare;
    desc.max_water_particles = desc
        .max_water_particles
        .max((first.positions.len() as u32).saturating_mul(2));
    let mut sim = Simulation::new(desc.clone()).map_err(e2s)?;
    let cam = match (eye, target) {
        (Some(e), Some(t)) => {
            let vp = viewport
                .or(scene_cam.map(|c| c.viewport()))
                .unwrap_or([400, 300]);
            let desc = look_at(
                e,
                t,
                spume::math::Vec3::y(),
                fov.unwrap_or(45.0).to_radians(),
                0.05,
                1000.0,
                vp,
            )
            .map_err(|e| format!("--eye/--target: {}", e.message))?;
            Camera::new(desc).map_err(e2s)?
        }
        (None, None) => {
            let c = scene_cam.ok_or(
                "foam needs a camera: --scene FILE with a [camera] table, or --eye X,Y,Z and --target X,Y,Z",
            )?;
            match viewport {
                Some(vp) => {
                    with_viewport(&c, vp).map_err(|e| format!("--viewport: {}", e.message))?
                }
                None => c,
            }
        }
        _ => return Err("give both --eye and --target (or neither, with --scene)".into()),
    };
    sim.set_camera(cam);

    let outputs = Outputs {
        png: png || !ply,
        ply: ply || !png,
        maps: false,
        water_ply: false,
    };
    let mode: ColorMode = match color {
        Some(c) => c.into(),
        None if compare => ColorMode::Comparison,
        None => ColorMode::Plain,
    };
    let name = cache
        .file_stem()
        .map(|s| s.to_string_lossy().replace(['#', '%'], ""))
        .unwrap_or_else(|| "cache".into());
    let out = out.unwrap_or_else(|| PathBuf::from(format!("out/foam-{name}")));
    std::fs::create_dir_all(&out).map_err(|e| format!("cannot create {}: {e}", out.display()))?;
    eprintln!(
        "foam on {}: {} frames at {fps} fps, {} particles in the first, grid {:?} of {:.4} m, {} workers -> {}",
        cache.display(),
        files.len(),
        first.positions.len(),
        sim.resolution(),
        desc.cell_size,
        sim.worker_count(),
        out.display()
    );
    let frames = Frames {
        out: &out,
        count: files.len() as u32,
        fps,
        outputs,
        mode,
        animation: !no_animation,
        compare,
        first: 1,
        checkpoint_every: None,
    };
    let (lo, hi) = (desc.domain_min, sim.domain_max());
    let radius = radius.unwrap_or(0.0);
    let mut first = Some(first);
    let mut warned = false;
    frame_loop(&mut sim, &frames, |sim, frame| {
        let path = &files[frame as usize - 1];
        let w = match first.take() {
            Some(w) => w,
            None => read_water_ply(path).map_err(e2s)?,
        };
        // Particles that left the domain are dropped (counted once in a warning).
        let inside: Vec<bool> = w
            .positions
            .iter()
            .map(|p| (0..3).all(|a| p[a] >= lo[a] && p[a] <= hi[a]))
            .collect();
        let dropped = inside.iter().filter(|k| !**k).count();
        if dropped > 0 && !warned {
            eprintln!(
                "spume: {}: {dropped} particles outside the domain {lo:?}..{hi:?} are left out (give a scene with a larger [sim] domain)",
                path.display()
            );
            warned = true;
        }
        let pick = |v: &[spume::math::Vec3]| -> Vec<[f32; 3]> {
            v.iter()
                .zip(&inside)
                .filter(|(_, k)| **k)
                .map(|(p, _)| (*p).into())
                .collect()
        };
        let (x, v) = (pick(&w.positions), pick(&w.velocities));
        let ids: Option<Vec<u64>> = w.ids.as_ref().map(|ids| {
            ids.iter()
                .zip(&inside)
                .filter(|(_, k)| **k)
                .map(|(i, _)| *i)
                .collect()
        });
        sim.set_water_particles(&WaterInput {
            positions: &x,
            velocities: &v,
            ids: ids.as_deref(),
            particle_radius: radius,
            ..Default::default()
        })
        .map_err(|e| format!("{}: {}", path.display(), e.message))?;
        Ok(vec![*sim.step(1.0 / fps).map_err(e2s)?])
    })
}
