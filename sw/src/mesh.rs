//! The plain indexed triangle mesh that the codec reads from and decodes to, and its topology.

/// An indexed triangle mesh: positions, optional per-vertex colours, triangles as vertex-index triples
/// whose cyclic order is the orientation.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Mesh {
    /// Vertex positions; a vertex's index is its id.
    pub positions: Vec<[f64; 3]>,
    /// 8-bit RGB per vertex, when the input had colours.
    pub colors: Option<Vec<[u8; 3]>>,
    /// Triangles as vertex ids, counter-clockwise seen from outside.
    pub triangles: Vec<[u32; 3]>,
}

impl Mesh {
    /// Vertices, used by a triangle or not.
    pub fn vertex_count(&self) -> usize {
        self.positions.len()
    }
    /// Triangles.
    pub fn triangle_count(&self) -> usize {
        self.triangles.len()
    }
}

/// The topology of a mesh as the paper's Table 1 counts it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Characteristics {
    /// Vertices used by at least one triangle.
    pub vertices: usize,
    /// Triangles (those with every vertex id in range).
    pub triangles: usize,
    /// Distinct undirected edges.
    pub edges: usize,
    /// Connected components (vertices joined by triangle edges).
    pub components: usize,
    /// Boundary loops: connected sets of edges used by exactly one triangle.
    pub boundary_loops: usize,
    /// Total genus by Euler's formula, V - E + F = 2C - 2G - B, when the mesh is edge-manifold (no edge
    /// in more than two triangles) and the formula gives a whole, non-negative G; `None` otherwise.
    pub genus: Option<usize>,
}

/// Union-find over vertex ids with path halving.
struct Dsu(Vec<u32>);

impl Dsu {
    fn new(n: usize) -> Dsu {
        Dsu((0..n as u32).collect())
    }
    fn find(&mut self, mut x: u32) -> u32 {
        while self.0[x as usize] != x {
            self.0[x as usize] = self.0[self.0[x as usize] as usize];
            x = self.0[x as usize];
        }
        x
    }
    fn union(&mut self, a: u32, b: u32) {
        let (a, b) = (self.find(a), self.find(b));
        if a != b {
            self.0[a as usize] = b;
        }
    }
}

/// Counts [`Characteristics`]. Triangles naming a vertex id out of range are left out.
pub fn characteristics(m: &Mesh) -> Characteristics {
    let n = m.positions.len();
    let mut edges: std::collections::HashMap<(u32, u32), u32> = std::collections::HashMap::new();
    let mut dsu = Dsu::new(n);
    let mut used = vec![false; n];
    let mut triangles = 0;
    for t in m.triangles.iter().filter(|t| t.iter().all(|&v| (v as usize) < n)) {
        triangles += 1;
        for i in 0..3 {
            let (a, b) = (t[i], t[(i + 1) % 3]);
            *edges.entry((a.min(b), a.max(b))).or_default() += 1;
            dsu.union(a, b);
            used[a as usize] = true;
        }
    }
    let components = (0..n as u32).filter(|&v| used[v as usize] && dsu.find(v) == v).count();
    let mut bd = Dsu::new(n);
    let mut on = vec![false; n];
    for (&(a, b), &c) in &edges {
        if c == 1 {
            bd.union(a, b);
            on[a as usize] = true;
            on[b as usize] = true;
        }
    }
    let boundary_loops = (0..n as u32).filter(|&v| on[v as usize] && bd.find(v) == v).count();
    let vertices = used.iter().filter(|&&u| u).count();
    let manifold = edges.values().all(|&c| c <= 2);
    let chi = vertices as i64 - edges.len() as i64 + triangles as i64;
    let twice_genus = 2 * components as i64 - boundary_loops as i64 - chi;
    let genus = (manifold && twice_genus >= 0 && twice_genus % 2 == 0).then_some((twice_genus / 2) as usize);
    Characteristics { vertices, triangles, edges: edges.len(), components, boundary_loops, genus }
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

    fn tetrahedron(offset: u32) -> Vec<[u32; 3]> {
        let o = offset;
        vec![[o, o + 2, o + 1], [o, o + 1, o + 3], [o + 1, o + 2, o + 3], [o, o + 3, o + 2]]
    }

    #[test]
    fn characteristics_of_closed_open_and_disjoint_meshes() {
        let c = characteristics(&crate::generate::sphere(6, 8));
        assert_eq!((c.components, c.boundary_loops, c.genus), (1, 0, Some(0)));
        let t = crate::generate::torus(12, 9);
        let c = characteristics(&t);
        assert_eq!((c.vertices, c.triangles, c.edges), (108, 216, 324));
        assert_eq!((c.components, c.boundary_loops, c.genus), (1, 0, Some(1)));
        // Two tetrahedra and a lone triangle: three components, one boundary loop, genus 0; an
        // unused vertex is not counted.
        let mut tris = tetrahedron(0);
        tris.extend(tetrahedron(4));
        tris.push([8, 9, 10]);
        let m = Mesh { positions: vec![[0.0; 3]; 12], colors: None, triangles: tris };
        let c = characteristics(&m);
        assert_eq!(
            c,
            Characteristics { vertices: 11, triangles: 9, edges: 15, components: 3, boundary_loops: 1, genus: Some(0) }
        );
        // Three triangles on one edge: not edge-manifold, no genus.
        let fin = Mesh { positions: vec![[0.0; 3]; 5], colors: None, triangles: vec![[0, 1, 2], [1, 0, 3], [0, 1, 4]] };
        assert_eq!(characteristics(&fin).genus, None);
        // Out-of-range ids are left out, not a panic.
        let bad = Mesh { positions: vec![[0.0; 3]; 3], colors: None, triangles: vec![[0, 1, 2], [0, 1, 7]] };
        assert_eq!(characteristics(&bad).triangles, 1);
    }

    #[test]
    fn torus_with_holes_counts_its_holes() {
        // Square holes cut out of a torus: each is a boundary loop; the genus stays 1.
        let m = crate::generate::torus_with_holes(64, 48, 6, 3);
        let c = characteristics(&m);
        assert_eq!((c.components, c.genus), (1, Some(1)));
        assert!(c.boundary_loops >= 1 && c.boundary_loops <= 6, "{c:?}");
    }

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
