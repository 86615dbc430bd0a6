//! Collision geometry attached to bodies, in the body frame. Distances are computed
//! elsewhere (the geometry layer); here shapes are plain data.

pub use mcplan_math::geometry::Geometry;

use crate::math::{Iso3, Real, Vec3};

/// A geometry placed on a body.
#[derive(Clone, Debug, PartialEq)]
pub struct CollisionShape {
    /// The URDF link it came from.
    pub link: String,
    /// Its placement in the body frame.
    pub body_from_shape: Iso3,
    /// The geometry.
    pub geometry: Geometry,
}

/// Why STL bytes could not be read.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum StlError {
    /// Shorter than its header says, or not STL at all.
    #[error("not an STL file ({0})")]
    Malformed(String),
    /// A coordinate is NaN or infinite.
    #[error("STL has a non-finite coordinate")]
    NonFinite,
}

/// Parses binary or ASCII STL into vertices and triangles, scaling by `scale`.
///
/// A scale with an odd number of negative components mirrors the mesh, which would turn it
/// inside out: the triangle winding is flipped then so normals still point outward
/// (COMAN's left links reuse right-side meshes with a negative scale).
pub fn parse_stl(bytes: &[u8], scale: Vec3) -> Result<(Vec<Vec3>, Vec<[u32; 3]>), StlError> {
    let raw = if is_binary_stl(bytes) {
        parse_binary(bytes)?
    } else {
        parse_ascii(bytes)?
    };
    let mirrored = scale.iter().filter(|s| **s < 0.0).count() % 2 == 1;
    let mut vertices = Vec::with_capacity(raw.len() * 3);
    let mut triangles = Vec::with_capacity(raw.len());
    for (k, tri) in raw.iter().enumerate() {
        for v in tri {
            if !v.iter().all(|c| c.is_finite()) {
                return Err(StlError::NonFinite);
            }
            vertices.push(v.component_mul(&scale));
        }
        let i = (3 * k) as u32;
        triangles.push(if mirrored { [i, i + 2, i + 1] } else { [i, i + 1, i + 2] });
    }
    Ok((vertices, triangles))
}

fn is_binary_stl(bytes: &[u8]) -> bool {
    if bytes.len() < 84 {
        return false;
    }
    let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
    // Many binary files start with "solid" too; the exact length is the reliable test.
    84 + 50 * n == bytes.len() as u64
}

fn parse_binary(bytes: &[u8]) -> Result<Vec<[Vec3; 3]>, StlError> {
    let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
    let f = |o: usize| f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]) as Real;
    let mut tris = Vec::with_capacity(n);
    for k in 0..n {
        let base = 84 + 50 * k + 12; // skip the facet normal: recomputed from winding
        let v = |i: usize| Vec3::new(f(base + 12 * i), f(base + 12 * i + 4), f(base + 12 * i + 8));
        tris.push([v(0), v(1), v(2)]);
    }
    Ok(tris)
}

fn parse_ascii(bytes: &[u8]) -> Result<Vec<[Vec3; 3]>, StlError> {
    let text = std::str::from_utf8(bytes).map_err(|_| StlError::Malformed("neither binary nor text".into()))?;
    if !text.trim_start().starts_with("solid") {
        return Err(StlError::Malformed("no 'solid' header".into()));
    }
    let mut tris = Vec::new();
    let mut current: Vec<Vec3> = Vec::with_capacity(3);
    for line in text.lines() {
        let mut words = line.split_whitespace();
        match words.next() {
            Some("vertex") => {
                let mut c = [0.0; 3];
                for slot in &mut c {
                    *slot = words
                        .next()
                        .and_then(|w| w.parse::<Real>().ok())
                        .ok_or_else(|| StlError::Malformed(format!("bad vertex line {line:?}")))?;
                }
                current.push(Vec3::new(c[0], c[1], c[2]));
            }
            Some("endfacet") => {
                if current.len() != 3 {
                    return Err(StlError::Malformed(format!("facet with {} vertices", current.len())));
                }
                tris.push([current[0], current[1], current[2]]);
                current.clear();
            }
            _ => {}
        }
    }
    if tris.is_empty() {
        return Err(StlError::Malformed("no facets".into()));
    }
    Ok(tris)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn binary_tetra() -> Vec<u8> {
        let p = [[0.0f32, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        // Outward-facing faces, counter-clockwise seen from outside.
        let faces = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        let mut out = vec![0u8; 80];
        out.extend_from_slice(&(faces.len() as u32).to_le_bytes());
        for f in faces {
            out.extend_from_slice(&[0u8; 12]);
            for i in f {
                for c in p[i] {
                    out.extend_from_slice(&c.to_le_bytes());
                }
            }
            out.extend_from_slice(&[0u8; 2]);
        }
        out
    }

    /// Signed volume: positive when the triangles face outward.
    fn volume(v: &[Vec3], t: &[[u32; 3]]) -> Real {
        t.iter()
            .map(|f| v[f[0] as usize].dot(&v[f[1] as usize].cross(&v[f[2] as usize])) / 6.0)
            .sum()
    }

    #[test]
    fn binary_and_mirror_keep_outward_winding() {
        let bytes = binary_tetra();
        let (v, t) = parse_stl(&bytes, Vec3::new(1.0, 1.0, 1.0)).unwrap();
        assert!((volume(&v, &t) - 1.0 / 6.0).abs() < 1e-12);
        let (v, t) = parse_stl(&bytes, Vec3::new(2.0, -1.0, 1.0)).unwrap();
        assert!(
            (volume(&v, &t) - 2.0 / 6.0).abs() < 1e-12,
            "mirrored mesh must stay outward"
        );
        assert!(v.iter().all(|p| p.y <= 0.0));
    }

    #[test]
    fn ascii_and_errors() {
        let text = "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n";
        let (v, t) = parse_stl(text.as_bytes(), Vec3::new(1.0, 1.0, 1.0)).unwrap();
        assert_eq!((v.len(), t.len()), (3, 1));
        assert!(parse_stl(b"garbage", Vec3::new(1.0, 1.0, 1.0)).is_err());
        assert!(parse_stl(b"solid x\nfacet\nvertex 0 0\nendfacet\n", Vec3::new(1.0, 1.0, 1.0)).is_err());
        let mut truncated = binary_tetra();
        truncated.truncate(120);
        assert!(parse_stl(&truncated, Vec3::new(1.0, 1.0, 1.0)).is_err());
    }
}
