//! The plain indexed triangle mesh that the codec reads from and decodes to.

/// An indexed triangle mesh: positions, optional per-vertex colours, triangles as vertex-index triples
/// whose cyclic order is the orientation.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    pub positions: Vec<[f64; 3]>,
    /// 8-bit RGB per vertex, when the input had colours.
    pub colors: Option<Vec<[u8; 3]>>,
    pub triangles: Vec<[u32; 3]>,
}

impl Mesh {
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }
}

/// Fan-triangulates a polygon from its first corner: (f0, fi, fi+1).
pub fn fan_triangulate(poly: &[u32], out: &mut Vec<[u32; 3]>) {
    for i in 1..poly.len().saturating_sub(1) {
        out.push([poly[0], poly[i], poly[i + 1]]);
    }
}

/// One level of midpoint subdivision: each triangle (a, b, c) becomes four, with a new vertex at the
/// midpoint of each edge, shared by the faces on both sides (edges are matched by their unordered
/// endpoints). Orientation is kept; colours are averaged. Degenerate faces (a repeated vertex) are
/// split like any other, so the result has exactly 4x the faces.
pub fn subdivide_midpoint(m: &Mesh) -> Mesh {
    use std::collections::HashMap;
    let mut positions = m.positions.clone();
    let mut colors = m.colors.clone();
    let mut mid: HashMap<(u32, u32), u32> = HashMap::with_capacity(m.triangles.len() * 3 / 2 + 16);
    let mut triangles = Vec::with_capacity(m.triangles.len() * 4);
    let mut midpoint = |a: u32, b: u32, positions: &mut Vec<[f64; 3]>, colors: &mut Option<Vec<[u8; 3]>>| -> u32 {
        let key = (a.min(b), a.max(b));
        *mid.entry(key).or_insert_with(|| {
            let (pa, pb) = (positions[a as usize], positions[b as usize]);
            positions.push([(pa[0] + pb[0]) / 2.0, (pa[1] + pb[1]) / 2.0, (pa[2] + pb[2]) / 2.0]);
            if let Some(c) = colors.as_mut() {
                let (ca, cb) = (c[a as usize], c[b as usize]);
                c.push([0, 1, 2].map(|i| ((ca[i] as u16 + cb[i] as u16) / 2) as u8));
            }
            (positions.len() - 1) as u32
        })
    };
    for &[a, b, c] in &m.triangles {
        if [a, b, c].iter().any(|&v| v as usize >= m.positions.len()) {
            continue;
        }
        let ab = midpoint(a, b, &mut positions, &mut colors);
        let bc = midpoint(b, c, &mut positions, &mut colors);
        let ca = midpoint(c, a, &mut positions, &mut colors);
        triangles.extend_from_slice(&[[a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca]]);
    }
    Mesh { positions, colors, triangles }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subdivision_quadruples_faces_and_shares_midpoints() {
        let m = crate::generate::torus(8, 5);
        let s = subdivide_midpoint(&m);
        assert_eq!(s.triangles.len(), 4 * m.triangles.len());
        // A closed mesh: V' = V + E, E = 3F/2.
        assert_eq!(s.positions.len(), m.positions.len() + 3 * m.triangles.len() / 2);
        // Still closed and consistently oriented: every directed edge once, its twin once.
        let mut directed = std::collections::HashSet::new();
        for t in &s.triangles {
            for i in 0..3 {
                assert!(directed.insert((t[i], t[(i + 1) % 3])));
            }
        }
        assert!(directed.iter().all(|&(a, b)| directed.contains(&(b, a))));
    }
}
