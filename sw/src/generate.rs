//! Meshes generated in code, by name and seed, for tests, golden traces and the demo.
//!
//! The random generator is a fixed SplitMix64 written here rather than a crate's RNG, so that a named
//! generator and seed give the same mesh on every build, forever (golden traces depend on it).

use crate::mesh::Mesh;
use std::f64::consts::TAU;

/// SplitMix64: tiny, fast, and stable by construction.
#[derive(Clone, Debug)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// The next pseudo-random number.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    /// Uniform in [0, n).
    pub fn below(&mut self, n: u64) -> u64 {
        ((self.next_u64() as u128 * n as u128) >> 64) as u64
    }
    /// Uniform in [0, 1).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// A UV sphere: `rings` latitude bands, `segments` longitudes, poles as single vertices (fans).
pub fn sphere(rings: u32, segments: u32) -> Mesh {
    let (rings, segments) = (rings.max(2), segments.max(3));
    let mut positions = vec![[0.0, 0.0, 1.0]];
    for r in 1..rings {
        let th = std::f64::consts::PI * r as f64 / rings as f64;
        for s in 0..segments {
            let ph = TAU * s as f64 / segments as f64;
            positions.push([th.sin() * ph.cos(), th.sin() * ph.sin(), th.cos()]);
        }
    }
    positions.push([0.0, 0.0, -1.0]);
    let south = positions.len() as u32 - 1;
    let idx = |r: u32, s: u32| 1 + (r - 1) * segments + (s % segments);
    let mut triangles = Vec::new();
    for s in 0..segments {
        triangles.push([0, idx(1, s), idx(1, s + 1)]);
    }
    for r in 1..rings - 1 {
        for s in 0..segments {
            let (a, b, c, d) = (idx(r, s), idx(r + 1, s), idx(r + 1, s + 1), idx(r, s + 1));
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    for s in 0..segments {
        triangles.push([south, idx(rings - 1, s + 1), idx(rings - 1, s)]);
    }
    Mesh { positions, colors: None, triangles }
}

/// A torus (genus 1) of `n` x `m` quads split into triangles.
pub fn torus(n: u32, m: u32) -> Mesh {
    torus_with_holes(n, m, 0, 0)
}

/// A torus with `holes` square holes of `hole_size` x `hole_size` quads punched at seeded-random places
/// (seed = holes): genus 1 plus boundary loops.
pub fn torus_with_holes(n: u32, m: u32, holes: u32, hole_size: u32) -> Mesh {
    let (n, m) = (n.max(3), m.max(3));
    let (big, small) = (1.0, 0.35);
    let mut positions = Vec::with_capacity((n * m) as usize);
    for i in 0..n {
        let u = TAU * i as f64 / n as f64;
        for j in 0..m {
            let v = TAU * j as f64 / m as f64;
            let r = big + small * v.cos();
            positions.push([r * u.cos(), r * u.sin(), small * v.sin()]);
        }
    }
    let mut cut = vec![false; (n * m) as usize];
    let mut rng = SplitMix64(holes as u64 ^ 0x5eed);
    for _ in 0..holes {
        let (ci, cj) = (rng.below(n as u64) as u32, rng.below(m as u64) as u32);
        for di in 0..hole_size {
            for dj in 0..hole_size {
                cut[(((ci + di) % n) * m + (cj + dj) % m) as usize] = true;
            }
        }
    }
    let id = |i: u32, j: u32| (i % n) * m + (j % m);
    let mut triangles = Vec::with_capacity((2 * n * m) as usize);
    for i in 0..n {
        for j in 0..m {
            if cut[(i * m + j) as usize] {
                continue;
            }
            let (a, b, c, d) = (id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1));
            triangles.push([a, b, c]);
            triangles.push([a, c, d]);
        }
    }
    Mesh { positions, colors: None, triangles }
}

/// A flat `w` x `h` grid of quads split into triangles, with `holes` seeded-random 2x2 holes.
pub fn grid_with_holes(w: u32, h: u32, holes: u32, seed: u64) -> Mesh {
    let (w, h) = (w.max(1), h.max(1));
    let mut positions = Vec::with_capacity(((w + 1) * (h + 1)) as usize);
    for y in 0..=h {
        for x in 0..=w {
            positions.push([x as f64, y as f64, 0.0]);
        }
    }
    let mut cut = vec![false; (w * h) as usize];
    let mut rng = SplitMix64(seed);
    for _ in 0..holes {
        let (cx, cy) = (rng.below(w as u64) as u32, rng.below(h as u64) as u32);
        for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
            if cx + dx < w && cy + dy < h {
                cut[((cy + dy) * w + cx + dx) as usize] = true;
            }
        }
    }
    let id = |x: u32, y: u32| y * (w + 1) + x;
    let mut triangles = Vec::new();
    for y in 0..h {
        for x in 0..w {
            if cut[(y * w + x) as usize] {
                continue;
            }
            let (a, b, c, d) = (id(x, y), id(x + 1, y), id(x + 1, y + 1), id(x, y + 1));
            if (x + y) % 2 == 0 {
                triangles.push([a, b, c]);
                triangles.push([a, c, d]);
            } else {
                triangles.push([a, b, d]);
                triangles.push([b, c, d]);
            }
        }
    }
    Mesh { positions, colors: None, triangles }
}

/// A random triangle soup over `vertices` vertices: non-manifold edges and vertices, duplicates, flipped
/// copies and degenerate faces all occur.
pub fn random_soup(vertices: u32, triangles: u32, seed: u64) -> Mesh {
    let vertices = vertices.max(1);
    let mut rng = SplitMix64(seed);
    let positions = (0..vertices).map(|_| [rng.unit(), rng.unit(), rng.unit()]).collect();
    let mut tris: Vec<[u32; 3]> = Vec::with_capacity(triangles as usize);
    for _ in 0..triangles {
        let t = match rng.below(8) {
            // Copy or flip an earlier face, or share one of its edges: non-manifold structure.
            0 if !tris.is_empty() => tris[rng.below(tris.len() as u64) as usize],
            1 if !tris.is_empty() => {
                let t = tris[rng.below(tris.len() as u64) as usize];
                [t[0], t[2], t[1]]
            }
            2 | 3 if !tris.is_empty() => {
                let t = tris[rng.below(tris.len() as u64) as usize];
                [t[1], t[0], rng.below(vertices as u64) as u32]
            }
            _ => [0; 3].map(|_| rng.below(vertices as u64) as u32),
        };
        tris.push(t);
    }
    Mesh { positions, colors: None, triangles: tris }
}

/// A generated mesh by name, as golden traces and the CLI name them.
pub fn by_name(name: &str, size: u32, seed: u64) -> Option<Mesh> {
    Some(match name {
        "sphere" => sphere(size.max(2), 2 * size.max(2)),
        "torus" => torus(2 * size.max(2), size.max(2)),
        "torus_holes" => torus_with_holes(2 * size.max(4), size.max(4), (size / 4).max(1), 2),
        "grid" => grid_with_holes(size.max(1), size.max(1), size / 3, seed),
        "soup" => random_soup(size.max(1), 2 * size.max(1), seed),
        _ => return None,
    })
}

/// Names of the mesh generators.
pub const GENERATORS: [&str; 5] = ["sphere", "torus", "torus_holes", "grid", "soup"];
