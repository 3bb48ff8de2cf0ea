//! Animated PNG (APNG) of the preview frames, encoded frame by frame as they come: one frame in
//! memory at a time, the file written through `NAME.tmp` and renamed by `finish`.

use super::preview::Image;
use crate::error::{Error, ErrorKind, Result};
use std::ffi::OsString;
use std::fs::File;
use std::io::{BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};

/// An APNG being written. Every frame must have the size of the first; at most `frames` frames.
/// Dropped without `finish` (an error, a panic), it removes its `.tmp` file.
pub struct Animation {
    path: PathBuf,
    tmp: PathBuf,
    frames: u32,
    delay: (u16, u16),
    size: [u32; 2],
    written: u32,
    writer: Option<png::Writer<BufWriter<File>>>,
}

impl Animation {
    /// An animation of at most `frames` frames (the count the file announces) shown at `fps`,
    /// looping. Nothing is written before the first `add`.
    pub fn new(path: &Path, frames: u32, fps: f32) -> Result<Animation> {
        if frames == 0 {
            return Err(Error::invalid("an animation needs at least 1 frame"));
        }
        if !(fps.is_finite() && fps > 0.0) {
            return Err(Error::invalid(format!(
                "animation fps must be finite and > 0, got {fps}"
            )));
        }
        let name = path.file_name().ok_or_else(|| {
            Error::invalid(format!("{} does not name a file to write", path.display()))
        })?;
        let mut tmp = OsString::from(name);
        tmp.push(".tmp");
        Ok(Animation {
            path: path.to_path_buf(),
            tmp: path.with_file_name(tmp),
            frames,
            delay: frame_delay(fps),
            size: [0, 0],
            written: 0,
            writer: None,
        })
    }

    /// Frames added so far.
    pub fn frames_written(&self) -> u32 {
        self.written
    }

    /// Encodes one more frame (8-bit RGB, as `Image::to_rgb8`) into the file.
    pub fn add(&mut self, image: &Image) -> Result<()> {
        if self.written >= self.frames {
            return Err(Error::invalid(format!(
                "{}: the animation was announced with {} frames; no more can be added",
                self.path.display(),
                self.frames
            )));
        }
        if self.writer.is_none() {
            let file = File::create(&self.tmp).map_err(|e| self.io(e))?;
            let mut enc = png::Encoder::new(BufWriter::new(file), image.width, image.height);
            enc.set_color(png::ColorType::Rgb);
            enc.set_depth(png::BitDepth::Eight);
            enc.set_animated(self.frames, 0).map_err(|e| self.io(e))?;
            enc.set_frame_delay(self.delay.0, self.delay.1)
                .map_err(|e| self.io(e))?;
            self.writer = Some(enc.write_header().map_err(|e| self.io(e))?);
            self.size = [image.width, image.height];
        }
        if [image.width, image.height] != self.size {
            return Err(Error::invalid(format!(
                "{}: frame {} is {} x {}, the animation is {} x {}",
                self.path.display(),
                self.written + 1,
                image.width,
                image.height,
                self.size[0],
                self.size[1]
            )));
        }
        let rgb = image.to_rgb8();
        let w = self.writer.as_mut().expect("opened above");
        if let Err(e) = w.write_image_data(&rgb) {
            return Err(self.io(e));
        }
        self.written += 1;
        Ok(())
    }

    /// Ends the file and renames it into place. When fewer frames than announced were added (a run
    /// stopped early), the file's frame count (acTL) is set to those added. Returns the frame
    /// count; with none added no file is written.
    pub fn finish(mut self) -> Result<u32> {
        let Some(w) = self.writer.take() else {
            return Ok(0);
        };
        w.finish().map_err(|e| self.io(e))?;
        if self.written < self.frames {
            set_frame_count(&self.tmp, self.written).map_err(|e| self.io(e))?;
        }
        std::fs::rename(&self.tmp, &self.path).map_err(|e| {
            Error::new(
                ErrorKind::Io,
                format!(
                    "cannot rename {} to {}: {e}",
                    self.tmp.display(),
                    self.path.display()
                ),
            )
        })?;
        Ok(self.written)
    }

    fn io(&self, e: impl std::fmt::Display) -> Error {
        Error::new(
            ErrorKind::Io,
            format!("cannot write {}: {e}", self.path.display()),
        )
    }
}

impl Drop for Animation {
    fn drop(&mut self) {
        if self.writer.take().is_some() || self.tmp.exists() {
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}

/// APNG frame delay num/den seconds for `fps` (exact for fps in thousandths up to 65.535),
/// in lowest terms.
pub fn frame_delay(fps: f32) -> (u16, u16) {
    let (n, d) = delay_terms(fps as f64);
    let g = gcd(n, d).max(1);
    (n / g, d / g)
}

fn gcd(a: u16, b: u16) -> u16 {
    if b == 0 {
        a
    } else {
        gcd(b, a % b)
    }
}

fn delay_terms(fps: f64) -> (u16, u16) {
    if fps >= 1.0 {
        // 1 / fps = k / (fps k), the largest k in 1000, 100, 10, 1 that keeps fps k in u16.
        for k in [1000.0, 100.0, 10.0, 1.0] {
            let den = (fps * k).round();
            if den <= u16::MAX as f64 {
                return (k as u16, den as u16);
            }
        }
        (1, u16::MAX)
    } else {
        // Longer than a second: (1000 / fps) / 1000, or whole seconds when that overflows.
        let ms = (1000.0 / fps).round();
        if ms <= u16::MAX as f64 {
            (ms as u16, 1000)
        } else {
            ((1.0 / fps).round().min(u16::MAX as f64) as u16, 1)
        }
    }
}

/// Rewrites num_frames of the acTL chunk (and its CRC) in the PNG at `path`.
fn set_frame_count(path: &Path, frames: u32) -> std::io::Result<()> {
    let mut f = std::fs::OpenOptions::new()
        .read(true)
        .write(true)
        .open(path)?;
    let mut at = 8u64;
    loop {
        f.seek(SeekFrom::Start(at))?;
        let mut head = [0u8; 8];
        f.read_exact(&mut head)?;
        let len = u32::from_be_bytes([head[0], head[1], head[2], head[3]]) as u64;
        match &head[4..8] {
            b"acTL" => {
                let mut data = [0u8; 8];
                f.read_exact(&mut data)?;
                data[..4].copy_from_slice(&frames.to_be_bytes());
                let mut typed = *b"acTL\0\0\0\0\0\0\0\0";
                typed[4..].copy_from_slice(&data);
                f.seek(SeekFrom::Start(at + 8))?;
                f.write_all(&data)?;
                f.write_all(&crc32(&typed).to_be_bytes())?;
                return f.sync_all();
            }
            b"IDAT" | b"IEND" => {
                return Err(std::io::Error::new(
                    std::io::ErrorKind::InvalidData,
                    "no acTL chunk before the image data",
                ))
            }
            _ => at += 12 + len,
        }
    }
}

/// CRC-32 (ISO 3309, as PNG chunks use) of `bytes`.
fn crc32(bytes: &[u8]) -> u32 {
    let mut c = !0u32;
    for &b in bytes {
        c ^= b as u32;
        for _ in 0..8 {
            c = if c & 1 != 0 {
                0xedb8_8320 ^ (c >> 1)
            } else {
                c >> 1
            };
        }
    }
    !c
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn crc_of_iend_is_the_png_constant() {
        assert_eq!(crc32(b"IEND"), 0xae42_6082);
    }

    #[test]
    fn delays() {
        assert_eq!(frame_delay(30.0), (1, 30));
        assert_eq!(frame_delay(24.5), (2, 49));
        assert_eq!(frame_delay(120.0), (1, 120));
        assert_eq!(frame_delay(0.5), (2, 1));
        assert_eq!(frame_delay(1e-9), (u16::MAX, 1));
    }
}
