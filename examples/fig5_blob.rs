//! The paper's Fig. 5 (Sec. 5.1): a rotating Gaussian blob of 1000 particles, omega_0 = 10 rad/s,
//! no gravity, 2 s, (a) with the angular momentum of Sec. 3.2 and (b) the base particle fluid alone
//! (see `spume::validation_fig5` for the base and for the reading of the method). Prints the total
//! angular momentum about the centre of mass, L(t) / L0, side by side, and writes
//! out/fig5_blob.png at t = 2 s: (a) left, (b) right; top row the core (1 m across, centred on the
//! particles' median), bottom row everything (20 m across, centred on the centre of mass);
//! particles coloured by their angular speed about the panel's centre, ((x - c) x v) / |x - c|^2
//! (blue 0, red omega_0 or more).
//!
//! `cargo run --release --example fig5_blob`

use spume::math::Vec3;
use spume::render::{heat, write_rgb_png};
use spume::validation_fig5::{run_blob, BlobParams, BlobRun};

fn main() -> Result<(), spume::Error> {
    let exec = spume::par::Exec::new(0)?;
    let params = BlobParams::default();
    let with = run_blob(&exec, params, true);
    let base = run_blob(&exec, params, false);

    println!(
        "rotating blob: {} particles, sigma {} m, omega_0 {} rad/s, dt {} s",
        params.particles, params.sigma, params.omega0, params.dt
    );
    println!(
        "L0 measured {:.6e}   analytic omega_0 sum m r^2 {:.6e}   Gaussian omega_0 N m 2 sigma^2 {:.6e}",
        with.l0, with.l0_sample, with.l0_gaussian
    );
    println!("  t (s)   L/L0 (a) method   (b) base   stored spin (a) / L0");
    for k in 0..=8 {
        let t = 0.25 * k as f32;
        println!(
            "  {:5.2}   {:15.4}   {:8.4}   {:20.4}",
            t,
            with.ratio_at(t),
            base.ratio_at(t),
            with.spin_at(t)
        );
    }
    let min = with.l_ratio.iter().copied().fold(f64::INFINITY, f64::min);
    println!(
        "method: lowest L/L0 over the run {min:.4}; spin stranded on isolated particles {:.4}",
        with.stranded_ratio
    );

    // Where L sits at the end: the tail thrown clear of the core (beyond 1 m of the median, no
    // neighbours, moving ballistically: its L is the same in both runs) and the core.
    for (name, run) in [("(a) method", &with), ("(b) base  ", &base)] {
        let (core, tail, n_tail, core0) = split(run, params.omega0);
        println!(
            "{name}: at 2 s L/L0 = core {core:.4} (held {core0:.4} at t = 0) + tail {tail:.4} \
             ({n_tail} particles in the tail)"
        );
    }

    let (pw, ph) = (400usize, 400usize);
    let (w, h) = (2 * pw, 2 * ph);
    let mut img = vec![0u8; w * h * 3];
    for (col, run) in [&with, &base].into_iter().enumerate() {
        for (row, (span, dot)) in [(1.0f32, 1isize), (20.0f32, 1isize)]
            .into_iter()
            .enumerate()
        {
            panel(
                &mut img,
                w,
                (col * pw, row * ph),
                (pw, ph),
                span,
                dot,
                run,
                params.omega0,
            );
        }
    }
    // Panel borders.
    for y in 0..h {
        for x in 0..w {
            if x == pw || y == ph {
                img[3 * (x + w * y)..3 * (x + w * y) + 3].copy_from_slice(&[90, 90, 90]);
            }
        }
    }
    std::fs::create_dir_all("out").ok();
    write_rgb_png(
        std::path::Path::new("out/fig5_blob.png"),
        w as u32,
        h as u32,
        &img,
    )?;
    println!("wrote out/fig5_blob.png ((a) with the method left, (b) without right)");
    Ok(())
}

/// Draws a run's final particles into the panel at `origin` (pixels) of size `size`, `span` metres
/// across, centred on the centre of mass, dots of (2 `dot` + 1) pixels.
#[allow(clippy::too_many_arguments)]
fn panel(
    img: &mut [u8],
    width: usize,
    origin: (usize, usize),
    size: (usize, usize),
    span: f32,
    dot: isize,
    run: &BlobRun,
    omega0: f32,
) {
    let c = if span < 5.0 {
        median(&run.positions)
    } else {
        run.positions.iter().sum::<Vec3>() / run.positions.len() as f32
    };
    let scale = size.0 as f32 / span;
    for (p, v) in run.positions.iter().zip(&run.velocities) {
        let r = p - c;
        let speed = (r.x * v.y - r.y * v.x) / r.norm_squared().max(1e-12);
        let colour = heat(speed.abs() / omega0);
        let i = ((p.x - c.x) * scale + size.0 as f32 / 2.0) as isize;
        let j = (size.1 as f32 / 2.0 - (p.y - c.y) * scale) as isize;
        for dj in -dot..=dot {
            for di in -dot..=dot {
                let (x, y) = (i + di, j + dj);
                if x >= 0 && y >= 0 && (x as usize) < size.0 && (y as usize) < size.1 {
                    let k = 3 * (origin.0 + x as usize + width * (origin.1 + y as usize));
                    img[k..k + 3].copy_from_slice(&colour);
                }
            }
        }
    }
}

/// Coordinate-wise median (the dense core, whatever the escaped tail does).
fn median(x: &[Vec3]) -> Vec3 {
    let mid = |f: fn(&Vec3) -> f32| {
        let mut a: Vec<f32> = x.iter().map(f).collect();
        a.sort_by(|p, q| p.total_cmp(q));
        a[a.len() / 2]
    };
    Vec3::new(mid(|p| p.x), mid(|p| p.y), 0.0)
}

/// L / L0 at the end of the particles within 1 m of the median (the core) and of the others (the
/// tail), how many the others are, and L / L0 of the core's particles at t = 0 (v = omega_0 x r),
/// all about the centre of mass of all particles, as the total.
fn split(run: &BlobRun, omega0: f32) -> (f64, f64, usize, f64) {
    let c = run.positions.iter().sum::<Vec3>() / run.positions.len() as f32;
    let m = median(&run.positions);
    let (mut core, mut tail, mut n, mut core0) = (0.0f64, 0.0f64, 0usize, 0.0f64);
    let scale = run.mass as f64 / run.l0;
    for ((p, v), p0) in run
        .positions
        .iter()
        .zip(&run.velocities)
        .zip(&run.initial_positions)
    {
        let r = p - c;
        let l = scale * (r.x as f64 * v.y as f64 - r.y as f64 * v.x as f64);
        if (p - m).norm() > 1.0 {
            tail += l;
            n += 1;
        } else {
            core += l;
            core0 += scale * omega0 as f64 * p0.norm_squared() as f64;
        }
    }
    (core, tail, n, core0)
}
