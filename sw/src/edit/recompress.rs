//! Recompression: re-encode the live mesh on the stream's quantization grid once edits have added enough
//! overhead, keeping session vertex ids; and finalizing a session.

use super::change::Undo;
use super::{corrupt, EditError, Session};
use crate::decode::{decode_all, Decoder, Event};
use crate::encode::EncodeOptions;
use crate::format::Header;
use crate::frontier::UNKNOWN;
use crate::mesh::Mesh;

impl Session {
    // ---- recompression -----------------------------------------------------------------------------

    pub(super) fn maybe_recompress(&mut self) -> Result<(), EditError> {
        if let Some(t) = self.opts.recompress_threshold {
            if self.overhead() > t {
                self.recompress()?;
            }
        }
        Ok(())
    }

    /// Gives this epoch's undo records the full vertex triples of their faces (a window may have met a
    /// face with corners on the dummy frontier), so they survive a recompression.
    pub(super) fn resolve_undo_faces(&mut self) -> Result<(), EditError> {
        let epoch = self.epoch;
        let needed = self.undo.iter().any(|u| matches!(u, Undo::Deleted { epoch: e, faces, .. } if *e == epoch && faces.iter().any(|f| f.contains(&UNKNOWN))));
        if !needed {
            return Ok(());
        }
        let mut by_bit = std::collections::HashMap::new();
        let mut d = Decoder::new(&self.bytes).map_err(|e| EditError::Stream(e.into()))?;
        loop {
            match d.step().map_err(|e| EditError::Stream(e.into()))? {
                Event::Triangle { v, op, bit, .. } => {
                    by_bit.insert(bit + op.code_len() as u64, v);
                }
                Event::NullEdge { .. } => {}
                Event::Finished => break,
            }
        }
        let to_session = self.to_session.clone();
        let sid = |x: u32| to_session.as_ref().map_or(x, |m| m[x as usize]);
        for u in &mut self.undo {
            if let Undo::Deleted { bits, faces, epoch: e } = u {
                if *e == epoch {
                    *faces = bits.iter().map(|b| by_bit[b].map(sid)).collect();
                }
            }
        }
        Ok(())
    }

    /// Gives this epoch's version 2 move records the position each vertex had before its move, which a
    /// recompression folds away.
    pub(super) fn resolve_undo_moves(&mut self) -> Result<(), EditError> {
        let epoch = self.epoch;
        let needed =
            self.undo.iter().any(|u| matches!(u, Undo::Overridden { epoch: e, before: None, .. } if *e == epoch));
        if !needed {
            return Ok(());
        }
        let (values, _) = crate::decode::version2_values(&self.bytes)?;
        let to_stream = self.to_stream.clone();
        for u in &mut self.undo {
            if let Undo::Overridden { v, before: b @ None, epoch: e, .. } = u {
                if *e == epoch {
                    let s = to_stream.as_ref().map_or(*v, |m| m[*v as usize]) as usize;
                    *b = Some([values[s][0], values[s][1], values[s][2]]);
                }
            }
        }
        Ok(())
    }

    /// Decodes the live mesh with session vertex ids (faceless vertices included).
    pub fn live_mesh(&self) -> Result<Mesh, EditError> {
        let d = decode_all(&self.bytes)?;
        let n = d.mesh.positions.len();
        let mut positions = vec![[0.0; 3]; n];
        let mut colors = d.mesh.colors.as_ref().map(|_| vec![[0u8; 3]; n]);
        for s in 0..n {
            let v = self.session_id(s as u32) as usize;
            positions[v] = d.mesh.positions[s];
            if let (Some(c), Some(dc)) = (&mut colors, &d.mesh.colors) {
                c[v] = dc[s];
            }
        }
        let triangles = d.mesh.triangles.iter().map(|t| t.map(|x| self.session_id(x))).collect();
        Ok(Mesh { positions, colors, triangles })
    }

    /// Recompresses the live mesh on the same quantization grid, keeping session vertex ids.
    pub fn recompress(&mut self) -> Result<(), EditError> {
        self.resolve_undo_faces()?;
        self.resolve_undo_moves()?;
        let mesh = self.live_mesh()?;
        let enc = self.encode_on_grid(&mesh, true, true)?;
        // Stream id of each session vertex.
        let to_stream: Vec<u32> = enc.index_map.iter().map(|&x| x as u32).collect();
        let mut to_session = vec![0u32; to_stream.len()];
        for (v, &s) in to_stream.iter().enumerate() {
            to_session[s as usize] = v as u32;
        }
        let identity = to_stream.iter().enumerate().all(|(v, &s)| v as u32 == s);
        self.bytes = enc.bytes;
        self.header = Header::parse(&self.bytes).map_err(|e| EditError::Stream(e.into()))?;
        self.to_stream = (!identity).then_some(to_stream);
        self.to_session = (!identity).then_some(to_session);
        self.epoch += 1;
        self.stats.recompressions += 1;
        self.index().map_err(EditError::Stream)?;
        self.load_overrides().map_err(EditError::Stream)?;
        Ok(())
    }

    /// Compresses `mesh` on this stream's grid (its bounding box and quantization bits).
    pub(super) fn encode_on_grid(
        &self,
        mesh: &Mesh,
        status_bits: bool,
        keep: bool,
    ) -> Result<crate::encode::Encoded, EditError> {
        let h = self.header;
        let opts = EncodeOptions {
            quant_bits: h.quant_bits,
            max_frontier: (h.max_frontier as usize).max(1 << 20),
            status_bits,
            keep_unreferenced: keep,
            // The same version: a recompression folds a version 2 stream's overrides back into its
            // vertex section.
            format_version: h.version,
            window_bits: if h.version >= 2 { h.window_bits } else { crate::positions::DEFAULT_WINDOW_BITS },
        };
        crate::encode::compress_on_grid(mesh, &opts, Some((h.bbox_min, h.bbox_max))).map_err(corrupt)
    }

    /// Ends the session: recompresses without status bits and drops faceless vertices. Returns the
    /// stream and, for each session vertex id, its id in the final stream (-1 when dropped).
    pub fn finalize(self) -> Result<(Vec<u8>, Vec<i64>), EditError> {
        let mesh = self.live_mesh()?;
        let enc = self.encode_on_grid(&mesh, false, false)?;
        Ok((enc.bytes, enc.index_map))
    }
}
