//! The paper's Fig. 9 (Sec. 5.1): water moved by the wave function of Eq. 17 with a random angular
//! velocity held fixed, foam advected with and without the angular transfer (Eq. 15). Prints the
//! dispersion over time and writes out/fig9_wave.png (with the method white, without red, water blue).
//!
//! `cargo run --release --example fig9_wave`

use spume::validation::{run_wave, Wave};

fn main() -> Result<(), spume::Error> {
    let exec = spume::par::Exec::new(0)?;
    let wave = Wave {
        v0: 0.2,
        y0: 0.1,
        lambda0: 1.0,
        f0: 0.5,
    };
    let (steps, dt) = (200, 0.01);
    let with = run_wave(&exec, wave, 100, 5000, 2.0, 20.0, 10.0, steps, dt, 9);
    let without = run_wave(&exec, wave, 100, 5000, 2.0, 20.0, 0.0, steps, dt, 9);
    println!("  t (s)   spread with / without (m)   |y_f - wave| with / without (m)");
    for s in (19..steps).step_by(20) {
        println!(
            "  {:5.2}   {:.4} / {:.4}               {:.4} / {:.4}",
            (s + 1) as f32 * dt,
            with.spread[s],
            without.spread[s],
            with.off_wave[s],
            without.off_wave[s]
        );
    }
    let (w, h) = (800usize, 300usize);
    let mut img = vec![0u8; w * h * 3];
    let (x0, x1) = (0.0f32, 2.6f32);
    let (y0, y1) = (-0.3f32, 0.3f32);
    let mut dot = |p: &spume::math::Vec3, c: [u8; 3]| {
        let i = ((p.x - x0) / (x1 - x0) * w as f32) as isize;
        let j = ((y1 - p.y) / (y1 - y0) * h as f32) as isize;
        if i >= 0 && j >= 0 && (i as usize) < w && (j as usize) < h {
            let k = 3 * (i as usize + w * j as usize);
            img[k..k + 3].copy_from_slice(&c);
        }
    };
    for p in &without.foam {
        dot(p, [230, 40, 40]);
    }
    for p in &with.foam {
        dot(p, [255, 255, 255]);
    }
    for p in &with.water {
        dot(p, [60, 120, 255]);
    }
    std::fs::create_dir_all("out").ok();
    spume::render::write_rgb_png(
        std::path::Path::new("out/fig9_wave.png"),
        w as u32,
        h as u32,
        &img,
    )?;
    println!("wrote out/fig9_wave.png");
    Ok(())
}
