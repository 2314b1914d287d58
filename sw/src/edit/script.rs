//! Edit scripts: a RON list of primitives, vertex ids as `cde decompress` lists them.
//!
//! `[ MoveVertex(v: 17, to: (0.25, -1.0, 3.5)), DeleteVertex(v: 5), DeleteEdge(v0: 3, v1: 9),
//!    DeleteFace(v0: 1, v1: 2, v2: 3), AddFace(v0: 1, v1: 2, v2: 7) ]`

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// One edit primitive (paper §4.1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
// Variant fields are described in each variant's doc (and its #[error] message, if any).
#[allow(missing_docs)]
pub enum EditOp {
    /// Sets the vertex's position (quantized to the stream's grid).
    /// Move vertex `v` to `to`.
    MoveVertex { v: u32, to: (f64, f64, f64) },
    /// Removes every live face that uses v.
    /// Delete every face of vertex `v`.
    DeleteVertex { v: u32 },
    /// Removes every live face that has both v0 and v1.
    /// Delete every face with the edge `v0`-`v1`.
    DeleteEdge { v0: u32, v1: u32 },
    /// Removes one live face with these vertices in this cyclic order (any rotation).
    /// Delete the face (`v0`, `v1`, `v2`).
    DeleteFace { v0: u32, v1: u32, v2: u32 },
    /// Adds the face with this orientation.
    /// Add the face (`v0`, `v1`, `v2`).
    AddFace { v0: u32, v1: u32, v2: u32 },
}

/// A coordinate in a message: plain when short, in exponent form when huge or tiny (the plain form
/// of 1e308 has 309 digits).
pub struct Coord(pub f64);

impl std::fmt::Display for Coord {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let x = self.0;
        if x == 0.0 || !x.is_finite() || (1e-4..1e9).contains(&x.abs()) {
            write!(f, "{x}")
        } else {
            write!(f, "{x:e}")
        }
    }
}

/// The op in the script's own syntax, e.g. `MoveVertex(v: 17, to: (0.25, -1, 3.5))`.
impl std::fmt::Display for EditOp {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            EditOp::MoveVertex { v, to: (x, y, z) } => {
                write!(f, "MoveVertex(v: {v}, to: ({}, {}, {}))", Coord(x), Coord(y), Coord(z))
            }
            EditOp::DeleteVertex { v } => write!(f, "DeleteVertex(v: {v})"),
            EditOp::DeleteEdge { v0, v1 } => write!(f, "DeleteEdge(v0: {v0}, v1: {v1})"),
            EditOp::DeleteFace { v0, v1, v2 } => write!(f, "DeleteFace(v0: {v0}, v1: {v1}, v2: {v2})"),
            EditOp::AddFace { v0, v1, v2 } => write!(f, "AddFace(v0: {v0}, v1: {v1}, v2: {v2})"),
        }
    }
}

/// Why an edit script failed.
#[derive(Debug, Error, Clone, PartialEq)]
// Variant fields are described in each variant's doc (and its #[error] message, if any).
#[allow(missing_docs)]
pub enum ScriptError {
    #[error("{0}")]
    /// The script does not parse.
    Parse(String),
    #[error("op {index} ({op}): {reason}")]
    /// Op `index` (0-based) `op` failed for `reason`.
    Op { index: usize, op: EditOp, reason: super::EditError },
}

/// Parses a RON script. Errors carry RON's line and column.
pub fn parse_script(text: &str) -> Result<Vec<EditOp>, ScriptError> {
    ron::from_str(text)
        .map_err(|e| ScriptError::Parse(format!("line {}, column {}: {}", e.position.line, e.position.col, e.code)))
}

/// Writes a script in the same syntax (one op per line).
pub fn to_ron(ops: &[EditOp]) -> String {
    let mut s = String::from("[\n");
    for op in ops {
        s.push_str("    ");
        s.push_str(&ron::to_string(op).expect("ops serialize"));
        s.push_str(",\n");
    }
    s.push_str("]\n");
    s
}

/// `n` add-face ops of random triples of distinct vertices among `vertices` (fixed `seed`), none a face
/// of `existing` with the same orientation nor a repeat of an earlier one: on a session whose live
/// faces are `existing` (session ids), every op applies. For measurements and tests of add-face at
/// scale.
pub fn random_add_faces(vertices: u32, existing: &[[u32; 3]], n: usize, seed: u64) -> Vec<EditOp> {
    assert!(vertices >= 3, "a face needs three vertices");
    // Same face, same orientation: the rotation that puts the smallest id first.
    let key = |t: [u32; 3]| {
        let i = (0..3).min_by_key(|&i| t[i]).unwrap_or(0);
        [t[i], t[(i + 1) % 3], t[(i + 2) % 3]]
    };
    let mut seen: std::collections::HashSet<[u32; 3]> = existing.iter().map(|&t| key(t)).collect();
    let mut rng = crate::generate::SplitMix64(seed);
    let mut ops = Vec::with_capacity(n);
    while ops.len() < n {
        let t = [0; 3].map(|_| rng.below(vertices as u64) as u32);
        if t[0] != t[1] && t[1] != t[2] && t[0] != t[2] && seen.insert(key(t)) {
            ops.push(EditOp::AddFace { v0: t[0], v1: t[1], v2: t[2] });
        }
    }
    ops
}

impl super::Session {
    /// Applies a script whole or not at all: on the first failing op the session is left exactly as it
    /// was before the script, and the error names the op.
    pub fn apply_script(&mut self, ops: &[EditOp]) -> Result<(), ScriptError> {
        let snapshot = self.clone();
        for (index, op) in ops.iter().enumerate() {
            if let Err(reason) = self.apply(op) {
                *self = snapshot;
                return Err(ScriptError::Op { index, op: *op, reason });
            }
        }
        Ok(())
    }
}

impl super::Session {
    /// Applies a batch of primitives in a region with shared incremental decompression (paper Fig. 6):
    /// with the paper's locate method, runs of delete-vertex ops locate all their vertices in one
    /// decoding window; with jumps each op is located on its own. Same semantics and
    /// all-or-nothing behaviour as [`Self::apply_script`].
    pub fn apply_batch(&mut self, ops: &[EditOp]) -> Result<(), ScriptError> {
        // Deletes and moves undo byte for byte (status bits flip back, a vertex record is rewritten) as
        // long as no recompression runs in between, so such a batch rolls back by undoing, without a
        // copy of the session; a batch that appends faces keeps a copy to restore.
        let snapshot = ops.iter().any(|o| matches!(o, EditOp::AddFace { .. })).then(|| self.clone());
        let depth = self.undo_depth();
        let mut i = 0;
        let mut failure = None;
        while i < ops.len() {
            let run = ops[i..].iter().take_while(|o| matches!(o, EditOp::DeleteVertex { .. })).count();
            // With jumps one delete-vertex decodes about 60 commands; a shared window (the paper's
            // method over all the run's vertices) only pays off for the paper's method.
            let shared = run > 1 && self.locate() == super::Locate::Paper;
            let result = if shared {
                let vs: Vec<u32> = ops[i..i + run]
                    .iter()
                    .map(|o| match o {
                        EditOp::DeleteVertex { v } => *v,
                        _ => unreachable!("the run holds delete-vertex ops only"),
                    })
                    .collect();
                self.delete_vertices(&vs).map_err(|(k, reason)| (i + k, reason))
            } else {
                self.apply_in_place(&ops[i]).map_err(|reason| (i, reason))
            };
            if let Err(e) = result {
                failure = Some(e);
                break;
            }
            i += if shared { run } else { 1 };
        }
        if failure.is_none() {
            if let Err(reason) = self.recompress_if_due() {
                failure = Some((ops.len().saturating_sub(1), reason));
            }
        }
        let Some((index, reason)) = failure else { return Ok(()) };
        match snapshot {
            Some(s) => *self = s,
            None => {
                while self.undo_depth() > depth {
                    if self.undo().is_err() {
                        break;
                    }
                }
            }
        }
        Err(ScriptError::Op { index, op: ops[index], reason })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_issue_syntax_parses_and_round_trips() {
        let text = "[ MoveVertex(v: 17, to: (0.25, -1.0, 3.5)), DeleteVertex(v: 5), DeleteEdge(v0: 3, v1: 9),
            DeleteFace(v0: 1, v1: 2, v2: 3), AddFace(v0: 1, v1: 2, v2: 7) ]";
        let ops = parse_script(text).unwrap();
        assert_eq!(ops.len(), 5);
        assert_eq!(ops[0], EditOp::MoveVertex { v: 17, to: (0.25, -1.0, 3.5) });
        assert_eq!(parse_script(&to_ron(&ops)).unwrap(), ops);
        assert!(matches!(parse_script("[ DeleteVertex(v: -1) ]"), Err(ScriptError::Parse(_))));
        assert!(matches!(parse_script("[ DeleteVertex(v: 1, w: 2) ]"), Err(ScriptError::Parse(_))));
        assert!(matches!(parse_script("[ Explode(v: 1) ]"), Err(ScriptError::Parse(_))));
    }
}
