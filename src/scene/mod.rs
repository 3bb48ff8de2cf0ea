//! Scene files (TOML) and the paper's scenes as presets (Sec. 5.2, Table 2).
//!
//! A scene names the domain, water, solids (boxes, spheres, OBJ meshes; spinning or keyframed),
//! emitters, force fields, the camera, foam parameters, run settings and named sizes. Errors name
//! the file, line, column and field; unknown fields are refused.

mod obj;
pub mod presets;
pub mod spec;

use crate::desc::{PressurePreconditioner, SimDesc, Transfer};
use crate::error::{Error, ErrorKind, Result};
use crate::math::camera::{look_at, Camera, CameraDesc, ClipDepth};
use crate::math::motion::{Key, MatrixLayout, Track};
use crate::math::{Isometry3, UnitQuaternion, Vec3};
use crate::sim::Simulation;
use crate::water::emitters::{EmitterDesc, EmitterShape};
use crate::water::forces::{Attractor, ForceField, Vortex};
use spec::*;
use std::path::{Path, PathBuf};

/// Run settings of a scene (used by the `spume` command; hosts choose their own dt).
#[derive(Clone, Debug, PartialEq)]
pub struct RunSettings {
    /// Largest simulation step (s). Default 0.006 (Table 1).
    pub dt: f32,
    pub fps: f32,
    pub frames: u32,
    /// Preview colour mode name ("plain", "angular", "comparison").
    pub color: String,
    /// The `[output]` table: directory (None = `out/<name>`) and what to write.
    pub out_dir: Option<String>,
    pub png: bool,
    pub ply: bool,
    pub maps: bool,
    pub compare: bool,
}

/// Most simulation steps one frame may take (a smaller fps or a larger dt).
pub const MAX_STEPS_PER_FRAME: u32 = 100_000;

impl RunSettings {
    /// Whole steps of at most `dt` per frame, and the step they take.
    pub fn steps_per_frame(&self) -> (u32, f32) {
        let frame = 1.0 / self.fps as f64;
        let n = (frame / self.dt as f64).ceil().max(1.0);
        let n = n.min(MAX_STEPS_PER_FRAME as f64) as u32;
        (n, (frame / n as f64) as f32)
    }

    /// Checks frames and fps (the message names the one that is wrong).
    pub fn check_frames(&self) -> std::result::Result<(), String> {
        if self.frames == 0 {
            return Err("frames must be at least 1".into());
        }
        if !(self.fps.is_finite() && self.fps > 0.0) {
            return Err(format!("fps must be finite and > 0, got {}", self.fps));
        }
        let steps = 1.0 / (self.fps as f64 * self.dt as f64);
        if steps > MAX_STEPS_PER_FRAME as f64 {
            return Err(format!(
                "fps {} with dt {} s means {steps:.0} steps a frame, more than {MAX_STEPS_PER_FRAME}: raise fps",
                self.fps, self.dt
            ));
        }
        Ok(())
    }
}

/// A parsed, checked scene file.
#[derive(Clone, Debug)]
pub struct Scene {
    spec: SceneSpec,
    /// Where it came from ("scenes/x.toml" or "preset:tornado"), for messages.
    origin: String,
    source: String,
    base_dir: Option<PathBuf>,
}

/// A scene built at one size: the simulation and how to run it.
pub struct Built {
    pub sim: Simulation,
    pub run: RunSettings,
    /// The scene camera (also set on `sim`).
    pub camera: Option<Camera>,
}

/// Largest scene file read (bytes).
const MAX_SCENE_BYTES: u64 = 16 << 20;
/// Largest OBJ file a scene's mesh solid reads (bytes; about 5 M triangles).
const MAX_OBJ_BYTES: u64 = 256 << 20;

/// Reads a text file of at most `max` bytes: a bigger one (or an endless one such as /dev/zero,
/// which read_to_string would read until memory runs out) is an error.
fn read_text(path: &Path, max: u64) -> std::io::Result<String> {
    use std::io::Read;
    let mut text = String::new();
    std::fs::File::open(path)?
        .take(max + 1)
        .read_to_string(&mut text)?;
    if text.len() as u64 > max {
        return Err(std::io::Error::other(format!(
            "it is larger than {} MiB",
            max >> 20
        )));
    }
    Ok(text)
}

impl Scene {
    /// Reads and checks a scene file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Scene> {
        let path = path.as_ref();
        let text = read_text(path, MAX_SCENE_BYTES).map_err(|e| {
            Error::new(
                ErrorKind::Io,
                format!("cannot read scene file {}: {e}", path.display()),
            )
        })?;
        Scene::parse(
            &text,
            &path.display().to_string(),
            path.parent().map(Path::to_path_buf),
        )
    }

    /// A built-in preset by name (see `presets::LIST`).
    pub fn preset(name: &str) -> Result<Scene> {
        let p = presets::find(name)?;
        Scene::parse(p.source, &format!("preset:{}", p.name), None)
    }

    /// A preset name or a path to a scene file.
    pub fn load(name_or_path: &str) -> Result<Scene> {
        if presets::LIST.iter().any(|p| p.name == name_or_path) {
            Scene::preset(name_or_path)
        } else if Path::new(name_or_path).exists() {
            Scene::from_file(name_or_path)
        } else {
            Err(Error::not_found(format!(
                "`{name_or_path}` is neither a preset ({}) nor an existing scene file",
                presets::names().join(", ")
            )))
        }
    }

    /// Parses scene text; `origin` names it in errors, `base_dir` resolves mesh paths.
    pub fn parse(text: &str, origin: &str, base_dir: Option<PathBuf>) -> Result<Scene> {
        let de = toml::Deserializer::new(text);
        let spec: SceneSpec = serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner();
            let at = inner
                .span()
                .map(|s| line_col(text, s.start))
                .map(|(l, c)| format!(":{l}:{c}"))
                .unwrap_or_default();
            let field = if path == "." || path.is_empty() {
                String::new()
            } else {
                format!(" field `{path}`:")
            };
            Error::invalid(format!(
                "{origin}{at}:{field} {}",
                inner.message().trim_end().replace('\n', "; ")
            ))
        })?;
        let scene = Scene {
            spec,
            origin: origin.to_string(),
            source: text.to_string(),
            base_dir,
        };
        scene.check()?;
        Ok(scene)
    }

    pub fn name(&self) -> &str {
        self.spec.name.as_deref().unwrap_or("scene")
    }

    pub fn description(&self) -> &str {
        self.spec.description.as_deref().unwrap_or("")
    }

    /// Sizes the scene defines (`--preview` is `preview`).
    pub fn sizes(&self) -> Vec<&str> {
        self.spec.size.keys().map(String::as_str).collect()
    }

    /// An error at a field (path such as `solid[1].radius`), with its line.
    fn err(&self, path: &str, msg: impl std::fmt::Display) -> Error {
        self.err_kind(ErrorKind::InvalidArgument, path, msg)
    }

    fn err_kind(&self, kind: ErrorKind, path: &str, msg: impl std::fmt::Display) -> Error {
        let at = locate(&self.source, path)
            .map(|(l, c)| format!(":{l}:{c}"))
            .unwrap_or_default();
        Error::new(kind, format!("{}{at}: field `{path}`: {msg}", self.origin))
    }

    /// Refuses a field given to `path` that its kind (`what`, e.g. "box solid") does not take.
    fn only_fields(
        &self,
        path: &str,
        what: &str,
        given: &[(&str, bool)],
        takes: &[&str],
    ) -> Result<()> {
        match given.iter().find(|(f, g)| *g && !takes.contains(f)) {
            None => Ok(()),
            Some((f, _)) => Err(self.err(
                &format!("{path}.{f}"),
                format!(
                    "a {what} does not take `{f}` (it takes {})",
                    takes.join(", ")
                ),
            )),
        }
    }

    /// Checks what can be checked without building (kinds, fields that belong together).
    fn check(&self) -> Result<()> {
        let s = &self.spec;
        for (i, so) in s.solid.iter().enumerate() {
            let p = format!("solid[{i}]");
            let kind = so
                .kind
                .as_deref()
                .ok_or_else(|| self.err(&p, "needs `type` = \"box\", \"sphere\" or \"mesh\""))?;
            let given = [
                ("min", so.min.is_some()),
                ("max", so.max.is_some()),
                ("center", so.center.is_some()),
                ("radius", so.radius.is_some()),
                ("path", so.path.is_some()),
                ("scale", so.scale.is_some()),
                ("rotation", so.rotation.is_some()),
                ("position", so.position.is_some()),
            ];
            let takes: &[&str] = match kind {
                "box" => &["min", "max"],
                "sphere" => &["center", "radius"],
                "mesh" => &["path", "scale", "rotation", "position"],
                other => {
                    return Err(self.err(
                        &format!("{p}.type"),
                        format!(
                            "unknown solid type `{other}`: use \"box\", \"sphere\" or \"mesh\""
                        ),
                    ))
                }
            };
            self.only_fields(&p, &format!("{kind} solid"), &given, takes)?;
            if so.spin.is_some() && so.keys.is_some() {
                return Err(self.err(&format!("{p}.keys"), "give `spin` or `keys`, not both"));
            }
        }
        for (i, e) in s.emitter.iter().enumerate() {
            let p = format!("emitter[{i}]");
            let shape = e.shape.as_deref().ok_or_else(|| {
                self.err(&p, "needs `shape` = \"box\", \"sphere\" or \"cylinder\"")
            })?;
            let given = [
                ("half_extents", e.half_extents.is_some()),
                ("radius", e.radius.is_some()),
                ("half_height", e.half_height.is_some()),
            ];
            let takes: &[&str] = match shape {
                "box" => &["half_extents"],
                "sphere" => &["radius"],
                "cylinder" => &["radius", "half_height"],
                other => {
                    return Err(self.err(
                        &format!("{p}.shape"),
                        format!(
                        "unknown emitter shape `{other}`: use \"box\", \"sphere\" or \"cylinder\""
                    ),
                    ))
                }
            };
            self.only_fields(&p, &format!("{shape} emitter"), &given, takes)?;
            if e.spin.is_some() && e.keys.is_some() {
                return Err(self.err(&format!("{p}.keys"), "give `spin` or `keys`, not both"));
            }
        }
        for (i, f) in s.force.iter().enumerate() {
            let p = format!("force[{i}]");
            let kind = f
                .kind
                .as_deref()
                .ok_or_else(|| self.err(&p, "needs `type` = \"vortex\" or \"attractor\""))?;
            let given = [
                ("axis", f.axis.is_some()),
                ("swirl", f.swirl.is_some()),
                ("inward", f.inward.is_some()),
                ("lift", f.lift.is_some()),
                ("ramp_start", f.ramp_start.is_some()),
                ("ramp_duration", f.ramp_duration.is_some()),
                ("strength", f.strength.is_some()),
            ];
            let takes: &[&str] = match kind {
                "vortex" => &[
                    "axis",
                    "swirl",
                    "inward",
                    "lift",
                    "ramp_start",
                    "ramp_duration",
                ],
                "attractor" => &["strength"],
                other => {
                    return Err(self.err(
                        &format!("{p}.type"),
                        format!("unknown force type `{other}`: use \"vortex\" or \"attractor\""),
                    ))
                }
            };
            self.only_fields(&p, &format!("{kind} force"), &given, takes)?;
        }
        if let Some(c) = &s.camera {
            let look = [
                ("eye", c.eye.is_some()),
                ("target", c.target.is_some()),
                ("up", c.up.is_some()),
                ("fov_y", c.fov_y.is_some()),
                ("near", c.near.is_some()),
                ("far", c.far.is_some()),
            ];
            let mats = [
                ("view", c.view.is_some()),
                ("projection", c.projection.is_some()),
                ("layout", c.layout.is_some()),
                ("clip_depth", c.clip_depth.is_some()),
                ("ndc_y_down", c.ndc_y_down.is_some()),
            ];
            let matrices = c.view.is_some() || c.projection.is_some();
            let unused = if matrices { &look[..] } else { &mats[..] };
            if let Some((f, _)) = unused.iter().find(|(_, given)| *given) {
                return Err(self.err(
                    &format!("camera.{f}"),
                    if matrices {
                        format!("`{f}` is for a look-at camera, but this one gives view/projection matrices")
                    } else {
                        format!("`{f}` is for a camera given by matrices (view and projection), but this one is a look-at camera (eye, target)")
                    },
                ));
            }
        }
        if let Some(c) = &s.run.color {
            if !["plain", "angular", "comparison"].contains(&c.as_str()) {
                return Err(self.err(
                    "run.color",
                    format!(
                        "unknown colour mode `{c}`: use \"plain\", \"angular\" or \"comparison\""
                    ),
                ));
            }
        }
        Ok(())
    }

    /// Overrides the file's `[sim] pressure_preconditioner` (as `spume bench --preconditioner`).
    pub fn set_pressure_preconditioner(&mut self, p: PressurePreconditioner) {
        self.spec.sim.pressure_preconditioner = Some(
            match p {
                PressurePreconditioner::Multigrid => "multigrid",
                PressurePreconditioner::Mic0 => "mic0",
            }
            .into(),
        );
    }

    /// The scene file's text.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// Builds the simulation at a named size (`None` = the scene's base values).
    pub fn build(&self, size: Option<&str>) -> Result<Built> {
        self.build_with(size, None, false)
    }

    /// `build` with a worker count (else the scene's) and the comparison mode forced on.
    pub fn build_with(
        &self,
        size: Option<&str>,
        workers: Option<u32>,
        compare_baseline: bool,
    ) -> Result<Built> {
        let s = &self.spec;
        let sz = match size {
            None => SizeSpec::default(),
            Some(n) => s.size.get(n).cloned().ok_or_else(|| {
                let have = self.sizes();
                Error::invalid(if have.is_empty() {
                    format!("{}: defines no sizes, so `{n}` is not available: run it without a size, or add a [size.{n}] table", self.origin)
                } else {
                    format!("{}: has no size `{n}`; it defines {}", self.origin, have.join(", "))
                })
            })?,
        };
        let size_path = |f: &str| format!("size.{}.{f}", size.unwrap_or(""));
        let mut d = SimDesc::default();
        let sim = &s.sim;
        if let Some(v) = sim.domain_min {
            d.domain_min = v;
        }
        if let Some(v) = sim.domain_max {
            d.domain_max = v;
        }
        let ext = (0..3)
            .map(|a| d.domain_max[a] - d.domain_min[a])
            .fold(0.0f32, f32::max);
        match (sz.resolution.or(sim.resolution), sim.cell_size) {
            (Some(_), Some(_)) if sz.resolution.is_none() => {
                return Err(self.err(
                    "sim.cell_size",
                    "give `resolution` or `cell_size`, not both",
                ))
            }
            (Some(r), _) => {
                if r < 2 {
                    let p = if sz.resolution.is_some() {
                        size_path("resolution")
                    } else {
                        "sim.resolution".into()
                    };
                    return Err(self.err(&p, format!("must be at least 2 cells, got {r}")));
                }
                d.cell_size = ext / r as f32;
            }
            (None, Some(c)) => d.cell_size = c,
            (None, None) => {}
        }
        macro_rules! set {
            ($src:expr, $dst:expr) => {
                if let Some(v) = $src {
                    $dst = v;
                }
            };
        }
        set!(sim.gravity, d.gravity);
        set!(sim.seed, d.seed);
        set!(sim.worker_count, d.worker_count);
        set!(sim.particles_per_cell, d.particles_per_cell);
        set!(sz.particles_per_cell, d.particles_per_cell);
        set!(sim.flip_ratio, d.flip_ratio);
        set!(sim.max_substeps, d.max_substeps);
        set!(sim.max_cfl, d.max_cfl);
        set!(sim.max_dt, d.max_dt);
        set!(sim.reseed, d.reseed);
        set!(sim.particle_separation, d.particle_separation);
        set!(sim.max_water_particles, d.max_water_particles);
        set!(sim.density, d.density);
        set!(sim.pressure_tolerance, d.pressure_tolerance);
        set!(sim.max_pressure_iterations, d.max_pressure_iterations);
        if let Some(t) = &sim.transfer {
            d.transfer = match t.as_str() {
                "flip" => Transfer::FlipPic,
                "apic" => Transfer::Apic,
                o => {
                    return Err(self.err(
                        "sim.transfer",
                        format!("unknown transfer `{o}`: use \"flip\" or \"apic\""),
                    ))
                }
            };
        }
        if let Some(t) = &sim.pressure_preconditioner {
            d.pressure_preconditioner = match t.as_str() {
                "multigrid" => PressurePreconditioner::Multigrid,
                "mic0" => PressurePreconditioner::Mic0,
                o => {
                    return Err(self.err(
                        "sim.pressure_preconditioner",
                        format!(
                            "unknown pressure_preconditioner `{o}`: use \"multigrid\" or \"mic0\""
                        ),
                    ))
                }
            };
        }
        let f = &s.foam;
        let fp = &mut d.foam;
        set!(f.max_foam_particles, fp.max_foam_particles);
        set!(sz.max_foam_particles, fp.max_foam_particles);
        set!(f.angular_momentum, fp.angular_momentum);
        set!(f.alpha, fp.alpha);
        set!(f.beta, fp.beta);
        set!(f.gamma, fp.gamma);
        set!(f.inertia_k, fp.inertia_k);
        set!(f.projective_spacing, fp.projective_spacing);
        set!(f.curvature_iterations, fp.curvature_iterations);
        set!(f.spawn_rate, fp.spawn_rate);
        set!(f.weber_min, fp.weber_min);
        set!(f.weber_max, fp.weber_max);
        set!(f.weber_length, fp.weber_length);
        set!(f.lifetime, fp.lifetime);
        set!(f.momentum_gain, fp.momentum_gain);
        set!(f.max_screen_density, fp.max_screen_density);
        set!(f.spray_drag, fp.spray_drag);
        set!(f.bubble_buoyancy, fp.bubble_buoyancy);
        set!(f.bubble_drag, fp.bubble_drag);
        set!(f.cohesion, fp.cohesion);
        set!(f.support, fp.support);
        set!(f.velocity_limit, fp.velocity_limit);
        set!(f.compare_baseline, fp.compare_baseline);
        set!(f.metrics, fp.metrics);
        if let Some(w) = workers {
            d.worker_count = w;
        }
        if compare_baseline || s.output.compare == Some(true) {
            fp.compare_baseline = true;
        }
        // Name the field the description refused: its message starts with the field's name.
        // A value from the chosen size table is named there, else in its own section.
        let from = |sized: bool, field: &str, section: &str| -> String {
            if sized {
                size_path(field)
            } else {
                format!("{section}.{field}")
            }
        };
        // Name the field the description refused: its message starts with the field's name.
        d.validate().map_err(|e| {
            let word: String = e
                .message
                .chars()
                .take_while(|c| c.is_alphanumeric() || *c == '_')
                .collect();
            let path = if e.message.contains("cells") {
                from(sz.resolution.is_some(), "resolution", "sim")
            } else if word == "particles_per_cell" {
                from(sz.particles_per_cell.is_some(), "particles_per_cell", "sim")
            } else if e.message.contains("weber_min") {
                "foam.weber_min".into()
            } else {
                ["foam", "sim"]
                    .iter()
                    .map(|sec| format!("{sec}.{word}"))
                    .find(|p| locate_key(&self.source, p))
                    .unwrap_or_else(|| "sim".into())
            };
            self.err_kind(e.kind, &path, &e.message)
        })?;

        let run = RunSettings {
            dt: sz.dt.or(s.run.dt).unwrap_or(0.006),
            fps: sz.fps.or(s.run.fps).unwrap_or(30.0),
            frames: sz.frames.or(s.run.frames).unwrap_or(90),
            color: s.run.color.clone().unwrap_or_else(|| "plain".into()),
            out_dir: s.output.dir.clone(),
            png: s.output.png.unwrap_or(true),
            ply: s.output.ply.unwrap_or(true),
            maps: s.output.maps.unwrap_or(false),
            compare: s.output.compare.unwrap_or(false) || d.foam.compare_baseline,
        };
        let dt_path = from(sz.dt.is_some(), "dt", "run");
        if !(run.dt.is_finite() && run.dt > 0.0 && run.dt <= d.max_dt) {
            return Err(self.err(
                &dt_path,
                format!(
                    "dt must be in (0, max_dt = {}] s, got {}{}",
                    d.max_dt,
                    run.dt,
                    if sz.dt.or(s.run.dt).is_none() {
                        " (the default): set [run] dt or raise max_dt"
                    } else {
                        ""
                    }
                ),
            ));
        }
        run.check_frames().map_err(|m| {
            let f = if m.contains("frames") {
                "frames"
            } else {
                "fps"
            };
            let sized = if f == "frames" {
                sz.frames.is_some()
            } else {
                sz.fps.is_some()
            };
            self.err(&from(sized, f, "run"), m)
        })?;

        let camera = match &s.camera {
            None => None,
            Some(c) => Some(self.camera(c, sz.viewport).map_err(|e| {
                if sz.viewport.is_some() {
                    self.err(&size_path("viewport"), &e.message)
                } else {
                    e
                }
            })?),
        };
        let mut simu = Simulation::new(d).map_err(|e| self.err("sim", &e.message))?;
        if let Some(c) = camera {
            simu.set_camera(c);
        }
        // Solids first, so water and emitters are not seeded inside them.
        for (i, so) in s.solid.iter().enumerate() {
            self.add_solid(&mut simu, i, so)?;
        }
        for (i, w) in s.water.iter().enumerate() {
            let p = format!("water[{i}]");
            let min = w.min.ok_or_else(|| self.err(&p, "needs `min`"))?;
            let max = w.max.ok_or_else(|| self.err(&p, "needs `max`"))?;
            simu.add_fluid_box(min, max, w.velocity.unwrap_or([0.0; 3]))
                .map_err(|e| self.err(&p, &e.message))?;
        }
        for (i, e) in s.emitter.iter().enumerate() {
            self.add_emitter(&mut simu, i, e)?;
        }
        for (i, f) in s.force.iter().enumerate() {
            let p = format!("force[{i}]");
            let center = Vec3::from(f.center.ok_or_else(|| self.err(&p, "needs `center`"))?);
            let field = match f.kind.as_deref() {
                Some("vortex") => {
                    let dv = Vortex::default();
                    ForceField::Vortex(Vortex {
                        center,
                        axis: f.axis.map(Vec3::from).unwrap_or(dv.axis),
                        radius: f.radius.unwrap_or(dv.radius),
                        swirl: f.swirl.unwrap_or(dv.swirl),
                        inward: f.inward.unwrap_or(dv.inward),
                        lift: f.lift.unwrap_or(dv.lift),
                        ramp_start: f.ramp_start.unwrap_or(dv.ramp_start),
                        ramp_duration: f.ramp_duration.unwrap_or(dv.ramp_duration),
                    })
                }
                _ => ForceField::Attractor(Attractor {
                    center,
                    strength: f.strength.ok_or_else(|| self.err(&p, "needs `strength`"))?,
                    radius: f.radius.ok_or_else(|| self.err(&p, "needs `radius`"))?,
                }),
            };
            simu.add_force_field(field)
                .map_err(|e| self.err(&p, &e.message))?;
        }
        for (i, k) in s.kill_box.iter().enumerate() {
            let p = format!("kill_box[{i}]");
            let min = k.min.ok_or_else(|| self.err(&p, "needs `min`"))?;
            let max = k.max.ok_or_else(|| self.err(&p, "needs `max`"))?;
            simu.add_kill_box(min, max)
                .map_err(|e| self.err(&p, &e.message))?;
        }
        Ok(Built {
            sim: simu,
            run,
            camera,
        })
    }

    fn camera(&self, c: &CameraSpec, viewport: Option<[u32; 2]>) -> Result<Camera> {
        let vp = viewport.or(c.viewport).unwrap_or([400, 300]);
        let desc = if c.view.is_some() || c.projection.is_some() {
            let m = |v: &Option<Vec<f32>>, f: &str| -> Result<[f32; 16]> {
                let v = v
                    .as_ref()
                    .ok_or_else(|| self.err("camera", format!("needs `{f}` (16 numbers)")))?;
                <[f32; 16]>::try_from(v.as_slice()).map_err(|_| {
                    self.err(
                        &format!("camera.{f}"),
                        format!("needs 16 numbers, got {}", v.len()),
                    )
                })
            };
            let layout = match c.layout.as_deref().unwrap_or("default") {
                "default" => MatrixLayout::Default,
                "transposed" => MatrixLayout::Transposed,
                o => {
                    return Err(self.err(
                        "camera.layout",
                        format!("unknown layout `{o}`: use \"default\" or \"transposed\""),
                    ))
                }
            };
            let clip_depth = match c.clip_depth.as_deref().unwrap_or("neg_one_to_one") {
                "neg_one_to_one" => ClipDepth::NegOneToOne,
                "zero_to_one" => ClipDepth::ZeroToOne,
                "one_to_zero" => ClipDepth::OneToZero,
                o => {
                    return Err(self.err(
                        "camera.clip_depth",
                        format!("unknown clip depth `{o}`: use \"neg_one_to_one\", \"zero_to_one\" or \"one_to_zero\""),
                    ))
                }
            };
            CameraDesc {
                view: m(&c.view, "view")?,
                projection: m(&c.projection, "projection")?,
                layout,
                clip_depth,
                ndc_y_down: c.ndc_y_down.unwrap_or(false),
                viewport: vp,
            }
        } else {
            let eye = c.eye.ok_or_else(|| self.err("camera", "needs `eye`"))?;
            let target = c
                .target
                .ok_or_else(|| self.err("camera", "needs `target`"))?;
            let fov = c.fov_y.unwrap_or(45.0);
            if !(fov > 0.0 && fov < 180.0) {
                return Err(self.err(
                    "camera.fov_y",
                    format!("must be in (0, 180) degrees, got {fov}"),
                ));
            }
            look_at(
                eye.into(),
                target.into(),
                c.up.map(Vec3::from).unwrap_or(Vec3::y()),
                fov.to_radians(),
                c.near.unwrap_or(0.05),
                c.far.unwrap_or(50.0),
                vp,
            )
            .map_err(|e| self.err("camera", &e.message))?
        };
        Camera::new(desc).map_err(|e| self.err("camera", &e.message))
    }

    fn rotation(&self, path: &str, r: &Option<RotationSpec>) -> Result<UnitQuaternion<f32>> {
        match r {
            None => Ok(UnitQuaternion::identity()),
            Some(r) => {
                let axis = Vec3::from(r.axis.unwrap_or([0.0, 1.0, 0.0]));
                if axis.norm() < 1e-6 || !axis.iter().all(|v| v.is_finite()) {
                    return Err(
                        self.err(&format!("{path}.axis"), "must be a finite, non-zero vector")
                    );
                }
                let deg = match (r.axis, r.degrees) {
                    (Some(_), None) => {
                        return Err(self.err(&format!("{path}.axis"), "an `axis` needs `degrees`"))
                    }
                    (_, d) => d.unwrap_or(0.0),
                };
                if !deg.is_finite() {
                    return Err(self.err(&format!("{path}.degrees"), "must be finite"));
                }
                Ok(UnitQuaternion::from_axis_angle(
                    &nalgebra::Unit::new_normalize(axis),
                    deg.to_radians(),
                ))
            }
        }
    }

    /// The motion of an object whose frame is `base` at rest, centred at `center`.
    fn track(
        &self,
        path: &str,
        base: Isometry3<f32>,
        center: Vec3,
        spin: &Option<SpinSpec>,
        keys: &Option<Vec<KeySpec>>,
    ) -> Result<Option<Track>> {
        let t = if let Some(sp) = spin {
            let p = format!("{path}.spin");
            let rate = sp
                .degrees_per_second
                .ok_or_else(|| self.err(&p, "needs `degrees_per_second`"))?;
            Track::Spin {
                base,
                pivot: sp.pivot.map(Vec3::from).unwrap_or(center),
                axis: sp.axis.map(Vec3::from).unwrap_or(Vec3::y()),
                rate: rate.to_radians(),
                start: sp.start.unwrap_or(0.0),
            }
        } else if let Some(ks) = keys {
            let mut out = Vec::with_capacity(ks.len());
            for (i, k) in ks.iter().enumerate() {
                let p = format!("{path}.keys[{i}]");
                let time = k.time.ok_or_else(|| self.err(&p, "needs `time`"))?;
                let rotation = self.rotation(
                    &p,
                    &Some(RotationSpec {
                        axis: k.axis,
                        degrees: k.degrees,
                    }),
                )?;
                out.push(Key {
                    time,
                    offset: k.position.map(Vec3::from).unwrap_or(Vec3::zeros()),
                    rotation,
                });
            }
            Track::Keys {
                base,
                center,
                keys: out,
            }
        } else {
            return Ok(None);
        };
        t.validate().map_err(|e| {
            self.err(
                &format!("{path}.{}", if spin.is_some() { "spin" } else { "keys" }),
                &e.message,
            )
        })?;
        Ok(Some(t))
    }

    fn add_solid(&self, sim: &mut Simulation, i: usize, so: &SolidSpec) -> Result<()> {
        let p = format!("solid[{i}]");
        let wrap = |e: Error| self.err(&p, &e.message);
        let (id, center) = match so.kind.as_deref() {
            Some("box") => {
                let min = so.min.ok_or_else(|| self.err(&p, "needs `min`"))?;
                let max = so.max.ok_or_else(|| self.err(&p, "needs `max`"))?;
                let c = (Vec3::from(min) + Vec3::from(max)) * 0.5;
                (sim.add_solid_box(min, max).map_err(wrap)?, c)
            }
            Some("sphere") => {
                let c = so.center.ok_or_else(|| self.err(&p, "needs `center`"))?;
                let r = so.radius.ok_or_else(|| self.err(&p, "needs `radius`"))?;
                (sim.add_solid_sphere(c, r).map_err(wrap)?, c.into())
            }
            _ => {
                let path = so
                    .path
                    .as_deref()
                    .ok_or_else(|| self.err(&p, "needs `path` (an OBJ file)"))?;
                let (text, shown) = match presets::asset(path) {
                    Some(t) if self.base_dir.is_none() => (t.to_string(), path.to_string()),
                    _ => {
                        let full = self
                            .base_dir
                            .as_ref()
                            .map(|b| b.join(path))
                            .unwrap_or_else(|| PathBuf::from(path));
                        let t = read_text(&full, MAX_OBJ_BYTES).map_err(|e| {
                            Error::new(
                                ErrorKind::Io,
                                format!(
                                    "{}: field `{p}.path`: cannot read {}: {e}",
                                    self.origin,
                                    full.display()
                                ),
                            )
                        })?;
                        (t, full.display().to_string())
                    }
                };
                let (mut pos, idx) = obj::parse(&text, &shown)
                    .map_err(|e| self.err(&format!("{p}.path"), &e.message))?;
                let scale = so.scale.unwrap_or(1.0);
                if !(scale.is_finite() && scale > 0.0) {
                    return Err(self.err(&format!("{p}.scale"), "must be finite and > 0"));
                }
                let rot = self.rotation(&format!("{p}.rotation"), &so.rotation)?;
                let off = Vec3::from(so.position.unwrap_or([0.0; 3]));
                for v in &mut pos {
                    *v = (rot * (Vec3::from(*v) * scale) + off).into();
                }
                // The centre spins and keys turn about: the middle of the bounding box.
                let (lo, hi) = pos.iter().fold(
                    (Vec3::repeat(f32::INFINITY), Vec3::repeat(f32::NEG_INFINITY)),
                    |(lo, hi), v| (lo.inf(&Vec3::from(*v)), hi.sup(&Vec3::from(*v))),
                );
                let c = (lo + hi) * 0.5;
                (sim.add_solid_mesh(&pos, &idx).map_err(wrap)?, c)
            }
        };
        if let Some(t) = self.track(&p, Isometry3::identity(), center, &so.spin, &so.keys)? {
            sim.animate_solid(id, t).map_err(wrap)?;
        }
        Ok(())
    }

    fn add_emitter(&self, sim: &mut Simulation, i: usize, e: &EmitterSpec) -> Result<()> {
        let p = format!("emitter[{i}]");
        let wrap = |er: Error| self.err(&p, &er.message);
        let shape = match e.shape.as_deref() {
            Some("box") => EmitterShape::Box {
                half_extents: e
                    .half_extents
                    .ok_or_else(|| self.err(&p, "needs `half_extents`"))?
                    .into(),
            },
            Some("sphere") => EmitterShape::Sphere {
                radius: e.radius.ok_or_else(|| self.err(&p, "needs `radius`"))?,
            },
            _ => EmitterShape::Cylinder {
                radius: e.radius.ok_or_else(|| self.err(&p, "needs `radius`"))?,
                half_height: e
                    .half_height
                    .ok_or_else(|| self.err(&p, "needs `half_height`"))?,
            },
        };
        let center = Vec3::from(e.center.ok_or_else(|| self.err(&p, "needs `center`"))?);
        let rot = self.rotation(&format!("{p}.rotation"), &e.rotation)?;
        let base = Isometry3::from_parts(nalgebra::Translation3::from(center), rot);
        let id = sim
            .add_emitter(EmitterDesc {
                shape,
                transform: base,
                velocity: e.velocity.map(Vec3::from).unwrap_or(Vec3::zeros()),
                rate: e.rate.ok_or_else(|| self.err(&p, "needs `rate` (m^3/s)"))?,
                enabled: e.enabled.unwrap_or(true),
            })
            .map_err(wrap)?;
        if let Some(t) = self.track(&p, base, center, &e.spin, &e.keys)? {
            sim.animate_emitter(id, t).map_err(wrap)?;
        }
        Ok(())
    }
}

/// 1-based line and column of a byte offset.
fn line_col(text: &str, at: usize) -> (usize, usize) {
    let at = at.min(text.len());
    let before = &text[..at];
    let line = before.matches('\n').count() + 1;
    let col = before.rfind('\n').map_or(at, |i| at - i - 1) + 1;
    (line, col)
}

/// Whether the file spells out this field path.
fn locate_key(text: &str, path: &str) -> bool {
    let Some((sec, key)) = path.split_once('.') else {
        return false;
    };
    toml_edit::ImDocument::parse(text)
        .ok()
        .and_then(|d| d.get(sec).and_then(|t| t.get(key)).map(|_| ()))
        .is_some()
}

/// Line and column of a field path (`solid[1].spin.axis`) in TOML text; the deepest part found.
fn locate(text: &str, path: &str) -> Option<(usize, usize)> {
    use toml_edit::{Item, Value};
    #[derive(Clone, Copy)]
    enum Node<'a> {
        Table(&'a toml_edit::Table),
        Aot(&'a toml_edit::ArrayOfTables),
        Value(&'a Value),
        Other,
    }
    fn of(it: &Item) -> Node<'_> {
        match it {
            Item::Table(t) => Node::Table(t),
            Item::ArrayOfTables(a) => Node::Aot(a),
            Item::Value(v) => Node::Value(v),
            Item::None => Node::Other,
        }
    }
    let doc: toml_edit::ImDocument<&str> = toml_edit::ImDocument::parse(text).ok()?;
    let mut node = Node::Table(doc.as_table());
    let mut best = None;
    for seg in path.split('.') {
        let (key, idx) = match seg.find('[') {
            Some(b) => (
                &seg[..b],
                seg[b..]
                    .trim_matches(|c| c == '[' || c == ']')
                    .parse::<usize>()
                    .ok(),
            ),
            None => (seg, None),
        };
        if !key.is_empty() {
            let next = match node {
                Node::Table(t) => t.get_key_value(key).map(|(k, v)| (k.span(), of(v))),
                Node::Value(Value::InlineTable(t)) => {
                    t.get_key_value(key).map(|(k, v)| (k.span(), of(v)))
                }
                _ => None,
            };
            let Some((span, n)) = next else { break };
            best = span.or(best);
            node = n;
        }
        if let Some(i) = idx {
            let next = match node {
                Node::Aot(a) => a.get(i).map(|t| (t.span(), Node::Table(t))),
                Node::Value(Value::Array(a)) => a.get(i).map(|v| (v.span(), Node::Value(v))),
                _ => None,
            };
            let Some((span, n)) = next else { break };
            best = span.or(best);
            node = n;
        }
    }
    best.map(|s| line_col(text, s.start))
}
