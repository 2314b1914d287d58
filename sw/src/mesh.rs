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
