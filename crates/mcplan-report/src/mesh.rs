//! The robot's visual meshes made compact for the page: STL's triangle soup welded into shared
//! vertices, positions quantised to 16 bits over each mesh's bounding box (COMAN's largest
//! part is 0.3 m across: a 5 µm step), and, past a triangle budget, decimated by vertex
//! clustering.

use std::collections::HashMap;

use mcplan_model::math::Vec3;

use crate::encode::Packed;

/// A mesh as the page reads it: `position = offset + step ⊙ quantised`.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct CompactMesh {
    /// The bounding box's lower corner (m).
    pub offset: [f64; 3],
    /// The quantisation step per axis (m).
    pub step: [f64; 3],
    /// Three `u16` per vertex.
    pub positions: Packed,
    /// Three vertex indices per triangle, counter-clockwise seen from outside.
    pub indices: Packed,
    /// Triangles kept.
    pub triangles: usize,
}

/// The grid cells of vertex clustering: a vertex's cell at `cell` metres.
fn cell_of(v: &Vec3, lower: &Vec3, cell: f64) -> [i64; 3] {
    let c = (v - lower) / cell;
    [c.x.floor() as i64, c.y.floor() as i64, c.z.floor() as i64]
}

/// Welds equal vertices (or, with `cell`, every vertex of a grid cell into the cell's first)
/// and drops the triangles that collapse.
fn weld(vertices: &[Vec3], triangles: &[[u32; 3]], cell: Option<f64>) -> (Vec<Vec3>, Vec<[u32; 3]>) {
    let lower = vertices.iter().fold(Vec3::repeat(f64::INFINITY), |m, v| m.inf(v));
    let mut index: HashMap<[i64; 3], u32> = HashMap::new();
    let mut kept: Vec<Vec3> = Vec::new();
    let mut map = Vec::with_capacity(vertices.len());
    for v in vertices {
        let key = match cell {
            Some(c) => cell_of(v, &lower, c),
            // Exact welding: the bits of the coordinates.
            None => [v.x.to_bits() as i64, v.y.to_bits() as i64, v.z.to_bits() as i64],
        };
        let id = *index.entry(key).or_insert_with(|| {
            kept.push(*v);
            (kept.len() - 1) as u32
        });
        map.push(id);
    }
    let mut out = Vec::with_capacity(triangles.len());
    let mut seen = std::collections::HashSet::new();
    for t in triangles {
        let m = [map[t[0] as usize], map[t[1] as usize], map[t[2] as usize]];
        if m[0] == m[1] || m[1] == m[2] || m[0] == m[2] {
            continue;
        }
        let mut key = m;
        key.sort_unstable();
        // Two faces on the same three vertices (a sliver welded flat) would fight in depth.
        if seen.insert((key, m)) {
            out.push(m);
        }
    }
    (kept, out)
}

/// The mesh welded and, while it has more than `max_triangles`, clustered on a grid that
/// grows by a quarter each round.
pub fn compact(vertices: &[Vec3], triangles: &[[u32; 3]], max_triangles: usize) -> Option<CompactMesh> {
    if vertices.is_empty() || triangles.is_empty() {
        return None;
    }
    let (mut v, mut t) = weld(vertices, triangles, None);
    let lower = v.iter().fold(Vec3::repeat(f64::INFINITY), |m, p| m.inf(p));
    let upper = v.iter().fold(Vec3::repeat(f64::NEG_INFINITY), |m, p| m.sup(p));
    let size = upper - lower;
    let mut cell = size.max() / 200.0;
    while t.len() > max_triangles && cell > 0.0 {
        (v, t) = weld(vertices, triangles, Some(cell));
        cell *= 1.25;
    }
    let step = size.map(|s| if s > 0.0 { s / f64::from(u16::MAX) } else { 1.0 });
    let quantised: Vec<u16> = v
        .iter()
        .flat_map(|p| (0..3).map(move |k| ((p[k] - lower[k]) / step[k]).round().clamp(0.0, 65535.0) as u16))
        .collect();
    let flat: Vec<u32> = t.iter().flatten().copied().collect();
    Some(CompactMesh {
        offset: lower.into(),
        step: step.into(),
        positions: Packed::u16(&quantised),
        indices: Packed::indices(&flat),
        triangles: t.len(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit cube as STL gives it: 12 triangles, 36 vertices.
    fn cube_soup() -> (Vec<Vec3>, Vec<[u32; 3]>) {
        let c = |i: usize| Vec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64);
        let faces = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        let mut v = Vec::new();
        for f in faces {
            for tri in [[f[0], f[1], f[2]], [f[0], f[2], f[3]]] {
                v.extend(tri.iter().map(|&i| c(i)));
            }
        }
        let t = (0..12).map(|k| [3 * k, 3 * k + 1, 3 * k + 2]).collect();
        (v, t)
    }

    #[test]
    fn welding_a_cube_soup_leaves_eight_vertices_and_twelve_triangles() {
        let (v, t) = cube_soup();
        let (kept, tris) = weld(&v, &t, None);
        assert_eq!((kept.len(), tris.len()), (8, 12));
        // Every triangle still names the corners it named (winding kept).
        for (k, tri) in tris.iter().enumerate() {
            for i in 0..3 {
                assert_eq!(kept[tri[i] as usize], v[t[k][i] as usize]);
            }
        }
        let m = compact(&v, &t, 100).unwrap();
        assert_eq!((m.positions.len, m.triangles), (24, 12));
        assert_eq!(m.offset, [0.0; 3]);
    }

    #[test]
    fn a_mesh_over_budget_is_clustered_below_it() {
        // A 60 × 60 grid of quads (7200 triangles) on the unit square.
        let n = 60;
        let mut v = Vec::new();
        let mut t = Vec::new();
        for i in 0..n {
            for j in 0..n {
                let p = |a: usize, b: usize| Vec3::new(a as f64 / n as f64, b as f64 / n as f64, 0.0);
                let base = v.len() as u32;
                v.extend([p(i, j), p(i + 1, j), p(i + 1, j + 1), p(i, j + 1)]);
                t.push([base, base + 1, base + 2]);
                t.push([base, base + 2, base + 3]);
            }
        }
        let m = compact(&v, &t, 1000).unwrap();
        assert!(m.triangles <= 1000 && m.triangles > 100, "{}", m.triangles);
    }
}
