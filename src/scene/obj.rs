//! Wavefront OBJ: vertices and faces (polygons fanned into triangles); the rest is skipped.

use crate::error::{Error, Result};

/// Positions and triangle indices; errors name the file and line.
pub fn parse(text: &str, origin: &str) -> Result<(Vec<[f32; 3]>, Vec<u32>)> {
    let mut pos = Vec::new();
    let mut idx = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let at = |msg: String| Error::invalid(format!("{origin}:{}: {msg}", n + 1));
        let line = line.split('#').next().unwrap_or("").trim();
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => {
                let mut v = [0.0f32; 3];
                for c in &mut v {
                    *c = it
                        .next()
                        .and_then(|s| s.parse().ok())
                        .filter(|x: &f32| x.is_finite())
                        .ok_or_else(|| at("a vertex needs 3 finite numbers".into()))?;
                }
                pos.push(v);
            }
            Some("f") => {
                let mut face = Vec::new();
                for tok in it {
                    let first = tok.split('/').next().unwrap_or("");
                    let i: i64 = first
                        .parse()
                        .map_err(|_| at(format!("bad face index `{tok}`")))?;
                    let k = if i > 0 {
                        i - 1
                    } else if i < 0 {
                        pos.len() as i64 + i
                    } else {
                        -1
                    };
                    if k < 0 || k >= pos.len() as i64 {
                        return Err(at(format!(
                            "face index {i} is outside the {} vertices read so far",
                            pos.len()
                        )));
                    }
                    face.push(k as u32);
                }
                if face.len() < 3 {
                    return Err(at("a face needs at least 3 vertices".into()));
                }
                for j in 1..face.len() - 1 {
                    idx.extend_from_slice(&[face[0], face[j], face[j + 1]]);
                }
            }
            _ => {}
        }
    }
    if idx.is_empty() {
        return Err(Error::invalid(format!("{origin}: no faces")));
    }
    Ok((pos, idx))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quads_are_fanned_and_negative_indices_resolve() {
        let (p, i) = parse(
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\nf -4 -3 -2\n",
            "t",
        )
        .unwrap();
        assert_eq!(p.len(), 4);
        assert_eq!(i, vec![0, 1, 2, 0, 2, 3, 0, 1, 2]);
    }

    #[test]
    fn errors_name_the_line() {
        let e = parse("v 0 0 0\nf 1 2 3\n", "m.obj").unwrap_err();
        assert!(e.message.starts_with("m.obj:2:"), "{}", e.message);
    }
}
