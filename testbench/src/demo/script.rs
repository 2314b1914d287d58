//! The demo's built-in edit script (pure): cut a region out of the mesh, patch part of the hole with
//! appended faces, and move the vertices around the cut; the demo then undoes the last step. The
//! script is checked against the plain indexed-mesh editor as it is built, so every op applies.

use std::collections::HashMap;
use sw::edit::generic::GenericEditor;
use sw::edit::EditOp;
use sw::Mesh;

/// What the built-in script does, for the summary.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ScriptPlan {
    pub ops: Vec<EditOp>,
    pub deleted_vertices: usize,
    pub added_faces: usize,
    pub moved_vertices: usize,
}

/// Vertices of `mesh` (stream order: ids as the editing session numbers them) sorted by distance
/// from vertex `center`, nearest first; only vertices that some face uses.
fn by_distance(mesh: &Mesh, center: usize) -> Vec<u32> {
    let c = mesh.positions[center];
    let mut used = vec![false; mesh.positions.len()];
    for t in &mesh.triangles {
        for &v in t {
            if let Some(u) = used.get_mut(v as usize) {
                *u = true;
            }
        }
    }
    let d2 = |p: [f64; 3]| (0..3).map(|i| (p[i] - c[i]) * (p[i] - c[i])).sum::<f64>();
    let mut v: Vec<u32> = (0..mesh.positions.len() as u32).filter(|&i| used[i as usize]).collect();
    v.sort_by(|&a, &b| d2(mesh.positions[a as usize]).total_cmp(&d2(mesh.positions[b as usize])).then(a.cmp(&b)));
    v
}

/// The region's centre: the used vertex farthest along `toward` (the one nearest a viewer looking
/// back along it, so a render shows the cut), or a third of the way into the vertex array.
fn centre(mesh: &Mesh, toward: Option<[f64; 3]>) -> usize {
    let Some(t) = toward else { return mesh.positions.len() / 3 };
    let mut used = vec![false; mesh.positions.len()];
    for tri in &mesh.triangles {
        for &v in tri {
            if let Some(u) = used.get_mut(v as usize) {
                *u = true;
            }
        }
    }
    let dot = |p: [f64; 3]| p[0] * t[0] + p[1] * t[1] + p[2] * t[2];
    (0..mesh.positions.len())
        .filter(|&i| used[i] && mesh.positions[i].iter().all(|c| c.is_finite()))
        .max_by(|&a, &b| dot(mesh.positions[a]).total_cmp(&dot(mesh.positions[b])).then(b.cmp(&a)))
        .unwrap_or(mesh.positions.len() / 3)
}

/// The built-in script for `mesh` (the decoded stream, whose vertex ids are the session's) in the
/// quantization box `bounds`: delete the vertices of a region (about 1.5% of them, 8 to 2,000) around
/// the vertex farthest along `toward` (a viewer's direction; without it, a third of the way into the
/// vertex array), re-add up to 12 of the region's faces as appended one-face components, and move the
/// 16 vertices next outside the region outward by 2% of the box diagonal (clamped into the box).
/// Empty for a mesh without faces.
pub fn builtin_script(mesh: &Mesh, bounds: ([f64; 3], [f64; 3]), toward: Option<[f64; 3]>) -> ScriptPlan {
    let mut plan = ScriptPlan::default();
    if mesh.triangles.is_empty() || mesh.positions.is_empty() {
        return plan;
    }
    let c0 = centre(mesh, toward);
    let order = by_distance(mesh, c0);
    if order.is_empty() {
        return plan;
    }
    let k = (order.len() / 64).clamp(8, 2000).min(order.len());
    let region: Vec<u32> = order[..k].to_vec();
    let in_region: HashMap<u32, ()> = region.iter().map(|&v| (v, ())).collect();
    let mut oracle = GenericEditor::new(mesh, bounds);
    let push = |op: EditOp, oracle: &mut GenericEditor, plan: &mut ScriptPlan| -> bool {
        if oracle.apply(&op).is_ok() {
            plan.ops.push(op);
            true
        } else {
            false
        }
    };
    for &v in &region {
        if push(EditOp::DeleteVertex { v }, &mut oracle, &mut plan) {
            plan.deleted_vertices += 1;
        }
    }
    let patches: Vec<[u32; 3]> = mesh
        .triangles
        .iter()
        .copied()
        .filter(|t| t.iter().all(|v| in_region.contains_key(v)) && t[0] != t[1] && t[1] != t[2] && t[0] != t[2])
        .take(12)
        .collect();
    for t in patches {
        if push(EditOp::AddFace { v0: t[0], v1: t[1], v2: t[2] }, &mut oracle, &mut plan) {
            plan.added_faces += 1;
        }
    }
    let (lo, hi) = bounds;
    let diag = (0..3).map(|i| (hi[i] - lo[i]) * (hi[i] - lo[i])).sum::<f64>().sqrt();
    let c = mesh.positions[c0];
    for &v in order[k..].iter().take(16) {
        let p = mesh.positions[v as usize];
        let d = [p[0] - c[0], p[1] - c[1], p[2] - c[2]];
        let len = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt().max(1e-12);
        let to: Vec<f64> = (0..3).map(|i| (p[i] + d[i] / len * 0.02 * diag).clamp(lo[i], hi[i])).collect();
        if push(EditOp::MoveVertex { v, to: (to[0], to[1], to[2]) }, &mut oracle, &mut plan) {
            plan.moved_vertices += 1;
        }
    }
    plan
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_builtin_script_cuts_patches_and_moves() {
        let m = sw::generate::torus_with_holes(40, 20, 4, 2);
        let enc = sw::compress(&m, &Default::default()).unwrap();
        let d = sw::decode_all(&enc.bytes).unwrap();
        let h = sw::Header::parse(&enc.bytes).unwrap();
        let plan = builtin_script(&d.mesh, (h.bbox_min, h.bbox_max), Some([0.5, 0.3, 0.8]));
        assert!(plan.deleted_vertices >= 8, "{plan:?}");
        assert!(plan.added_faces > 0 && plan.moved_vertices == 16, "{plan:?}");
        assert_eq!(plan.ops.len(), plan.deleted_vertices + plan.added_faces + plan.moved_vertices);
        // Every op applies on a fresh session too.
        let mut s = sw::edit::Session::open(&enc.bytes, Default::default()).unwrap();
        s.apply_script(&plan.ops).unwrap();
    }
}
