//! Little-endian binary encoding for checkpoints: an encoder into a byte vector and a decoder
//! whose every read is checked (a short buffer is an error naming what was being read).

use crate::error::{Error, Result};
use crate::math::{Isometry3, UnitQuaternion, Vec3};
use nalgebra::{Quaternion, Translation3};

/// FNV-1a, 64 bits, over the payload.
pub fn checksum(bytes: &[u8]) -> u64 {
    let mut h = 0xcbf2_9ce4_8422_2325u64;
    for &b in bytes {
        h = (h ^ b as u64).wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Whether no id repeats (a checkpoint's particle ids must not: the API promises unique ids).
pub fn all_unique<T: Ord + Copy>(ids: &[T]) -> bool {
    let mut s = ids.to_vec();
    s.sort_unstable();
    s.windows(2).all(|w| w[0] != w[1])
}

#[derive(Default)]
pub struct Enc(pub Vec<u8>);

impl Enc {
    pub fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    pub fn bool(&mut self, v: bool) {
        self.u8(v as u8);
    }
    pub fn u32(&mut self, v: u32) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    pub fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    pub fn f32(&mut self, v: f32) {
        self.u32(v.to_bits());
    }
    pub fn f64(&mut self, v: f64) {
        self.u64(v.to_bits());
    }
    pub fn len(&mut self, n: usize) {
        self.u64(n as u64);
    }
    pub fn f32s(&mut self, v: &[f32]) {
        self.len(v.len());
        v.iter().for_each(|&x| self.f32(x));
    }
    pub fn u32s(&mut self, v: &[u32]) {
        self.len(v.len());
        v.iter().for_each(|&x| self.u32(x));
    }
    pub fn u64s(&mut self, v: &[u64]) {
        self.len(v.len());
        v.iter().for_each(|&x| self.u64(x));
    }
    pub fn bytes(&mut self, v: &[u8]) {
        self.len(v.len());
        self.0.extend_from_slice(v);
    }
    pub fn bools(&mut self, v: &[bool]) {
        self.len(v.len());
        v.iter().for_each(|&x| self.bool(x));
    }
    pub fn vec3(&mut self, v: &Vec3) {
        v.iter().for_each(|&x| self.f32(x));
    }
    pub fn vec3s(&mut self, v: &[Vec3]) {
        self.len(v.len());
        v.iter().for_each(|x| self.vec3(x));
    }
    pub fn arr3(&mut self, v: &[f32; 3]) {
        v.iter().for_each(|&x| self.f32(x));
    }
    pub fn quat(&mut self, q: &UnitQuaternion<f32>) {
        q.coords.iter().for_each(|&x| self.f32(x));
    }
    pub fn iso(&mut self, i: &Isometry3<f32>) {
        self.vec3(&i.translation.vector);
        self.quat(&i.rotation);
    }
}

pub struct Dec<'a> {
    buf: &'a [u8],
    at: usize,
}

impl<'a> Dec<'a> {
    pub fn new(buf: &'a [u8]) -> Dec<'a> {
        Dec { buf, at: 0 }
    }
    pub fn done(&self) -> bool {
        self.at == self.buf.len()
    }
    fn take(&mut self, n: usize, what: &str) -> Result<&'a [u8]> {
        if self.buf.len() - self.at < n {
            return Err(Error::invalid(format!(
                "checkpoint is corrupt: it ends at byte {} while reading {what}",
                self.buf.len()
            )));
        }
        let s = &self.buf[self.at..self.at + n];
        self.at += n;
        Ok(s)
    }
    pub fn u8(&mut self, what: &str) -> Result<u8> {
        Ok(self.take(1, what)?[0])
    }
    pub fn bool(&mut self, what: &str) -> Result<bool> {
        match self.u8(what)? {
            0 => Ok(false),
            1 => Ok(true),
            v => Err(Error::invalid(format!(
                "checkpoint is corrupt: {what} is {v}, not a boolean"
            ))),
        }
    }
    pub fn u32(&mut self, what: &str) -> Result<u32> {
        Ok(u32::from_le_bytes(self.take(4, what)?.try_into().unwrap()))
    }
    pub fn u64(&mut self, what: &str) -> Result<u64> {
        Ok(u64::from_le_bytes(self.take(8, what)?.try_into().unwrap()))
    }
    pub fn f32(&mut self, what: &str) -> Result<f32> {
        Ok(f32::from_bits(self.u32(what)?))
    }
    pub fn f64(&mut self, what: &str) -> Result<f64> {
        Ok(f64::from_bits(self.u64(what)?))
    }
    /// A length whose items take at least `item` bytes each (checked against what is left).
    pub fn len(&mut self, item: usize, what: &str) -> Result<usize> {
        let n = self.u64(what)?;
        let left = (self.buf.len() - self.at) as u64;
        if n.saturating_mul(item.max(1) as u64) > left {
            return Err(Error::invalid(format!(
                "checkpoint is corrupt: {what} has {n} entries, more than the {left} bytes left"
            )));
        }
        Ok(n as usize)
    }
    pub fn f32s(&mut self, what: &str) -> Result<Vec<f32>> {
        let n = self.len(4, what)?;
        (0..n).map(|_| self.f32(what)).collect()
    }
    pub fn u32s(&mut self, what: &str) -> Result<Vec<u32>> {
        let n = self.len(4, what)?;
        (0..n).map(|_| self.u32(what)).collect()
    }
    pub fn u64s(&mut self, what: &str) -> Result<Vec<u64>> {
        let n = self.len(8, what)?;
        (0..n).map(|_| self.u64(what)).collect()
    }
    pub fn bytes(&mut self, what: &str) -> Result<Vec<u8>> {
        let n = self.len(1, what)?;
        Ok(self.take(n, what)?.to_vec())
    }
    pub fn bools(&mut self, what: &str) -> Result<Vec<bool>> {
        let n = self.len(1, what)?;
        (0..n).map(|_| self.bool(what)).collect()
    }
    pub fn vec3(&mut self, what: &str) -> Result<Vec3> {
        Ok(Vec3::new(self.f32(what)?, self.f32(what)?, self.f32(what)?))
    }
    pub fn vec3s(&mut self, what: &str) -> Result<Vec<Vec3>> {
        let n = self.len(12, what)?;
        (0..n).map(|_| self.vec3(what)).collect()
    }
    pub fn arr3(&mut self, what: &str) -> Result<[f32; 3]> {
        Ok([self.f32(what)?, self.f32(what)?, self.f32(what)?])
    }
    /// The coordinates as stored: no renormalisation, so motions stay bit-exact.
    pub fn quat(&mut self, what: &str) -> Result<UnitQuaternion<f32>> {
        let q = [
            self.f32(what)?,
            self.f32(what)?,
            self.f32(what)?,
            self.f32(what)?,
        ];
        Ok(UnitQuaternion::new_unchecked(Quaternion::new(
            q[3], q[0], q[1], q[2],
        )))
    }
    pub fn iso(&mut self, what: &str) -> Result<Isometry3<f32>> {
        let t = self.vec3(what)?;
        let r = self.quat(what)?;
        Ok(Isometry3::from_parts(Translation3::from(t), r))
    }
}
