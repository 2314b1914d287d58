//! A small software rasterizer for `cde render`: draws the live triangles that the golden decoder or
//! the cycle model emits, so an edit can be seen, and seen to be decoded the same way by the hardware.
//! Pure: no file or terminal I/O.
//!
//! * Projection: **orthographic**. The camera turns about the world's up axis, +Y by default
//!   (`azimuth`, degrees; 0 looks along -Z, with +X to the right and +Y up) and then tilts
//!   (`elevation`, degrees; positive looks down from above). With [`Up::Z`] (scanned meshes are often
//!   Z-up) +Z is up and azimuth 0 looks along +Y, +X still to the right. The default framing fits the projection of the bounding box of *all*
//!   positions (so deleting faces does not move the camera) into [`FILL`] of the image at `zoom` 1,
//!   centred; `zoom` 2 shows half the width.
//! * Coverage: vertices snap to 1/256 pixel ([`SUBPIXEL_BITS`]); integer edge functions are evaluated
//!   at pixel centres with the top-left fill rule (Direct3D's: a pixel centre on an edge belongs to the
//!   triangle when the edge is a top edge or a left one), so triangles that share an edge leave no gap
//!   and cover no pixel twice.
//! * Visibility: a z-buffer (nearest wins, the earlier triangle on a tie). Back faces are drawn too
//!   (decoded meshes are open) in a red tint, so a hole shows the inside or the background.
//! * Shading: [`Shading::Flat`] is unlit, one colour for front faces and one for back faces;
//!   [`Shading::Lambert`] is per-face diffuse lighting (faceted) from a light fixed to the camera,
//!   above and left of the viewer, plus an ambient term.
//!
//! [`golden_scene`] and [`model_scene`] turn a stream into (positions, live triangles); [`encode_png`]
//! writes an [`Image`] as deterministic PNG bytes.

use std::fmt;
use std::str::FromStr;

/// Share of the image the projected bounding box fills at zoom 1 (in its limiting dimension).
pub const FILL: f64 = 0.9;
/// Fractional bits of the snapped vertex coordinates (1/256 pixel).
pub const SUBPIXEL_BITS: u32 = 8;
/// Largest image width or height.
pub const MAX_DIM: u32 = 8192;
/// Largest pixel count (width x height): 4096 x 4096.
pub const MAX_PIXELS: u64 = 1 << 24;
/// Triangles with a vertex farther than this from the image (in pixels) are skipped, so the integer
/// edge functions cannot overflow (counted in [`RenderStats::outside`]).
pub const GUARD_BAND: f64 = (1u64 << 20) as f64;

/// Colour of front faces (a light clay).
pub const FRONT_COLOUR: [u8; 3] = [214, 200, 178];
/// Colour of back faces (a dark red tint: the inside of an open mesh).
pub const BACK_COLOUR: [u8; 3] = [176, 64, 64];
/// Default background (dark slate).
pub const DEFAULT_BACKGROUND: [u8; 3] = [38, 42, 52];
const AMBIENT: f64 = 0.22;
const DIFFUSE: f64 = 0.78;
/// Light direction in camera space (x right, y up, z toward the viewer), not normalised.
const LIGHT: [f64; 3] = [-0.45, 0.6, 1.0];

/// The `--view` syntax, for the CLI's help.
pub const VIEW_SYNTAX: &str = "comma-separated KEY=VALUE: az=DEG (azimuth about the up axis, default 30), el=DEG \
(elevation, default 20), up=y|z (the world's up axis, default y), zoom=F (default 1: the bounding box fills 90%), size=WxH (default 800x600, at most \
8192 a side and 4096x4096 pixels), shade=flat|lambert (default lambert), bg=RRGGBB (hex, default 262a34); \
orthographic; e.g. az=0,el=0,zoom=1.2,size=1024x768,shade=flat";

/// Which world axis points up on screen.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Up {
    #[default]
    Y,
    Z,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Shading {
    /// Unlit: [`FRONT_COLOUR`] and [`BACK_COLOUR`] as they are.
    Flat,
    /// Per-face diffuse light from above-left of the viewer, plus ambient.
    #[default]
    Lambert,
}

/// The camera and the picture.
#[derive(Clone, Debug, PartialEq)]
pub struct View {
    /// Degrees about the up axis; with +Y up, 0 looks along -Z (+X right) and 90 along -X.
    pub azimuth: f64,
    /// Degrees of tilt; positive looks down on the mesh from above.
    pub elevation: f64,
    pub up: Up,
    /// Magnification over the default framing (> 0).
    pub zoom: f64,
    pub width: u32,
    pub height: u32,
    pub shading: Shading,
    pub background: [u8; 3],
}

impl Default for View {
    fn default() -> Self {
        View {
            azimuth: 30.0,
            elevation: 20.0,
            up: Up::Y,
            zoom: 1.0,
            width: 800,
            height: 600,
            shading: Shading::Lambert,
            background: DEFAULT_BACKGROUND,
        }
    }
}

/// A `--view` string that cannot be used.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("bad view item `{item}`: {reason}")]
pub struct ViewError {
    pub item: String,
    pub reason: String,
}

impl View {
    /// Parses `KEY=VALUE,...` over the defaults (see [`VIEW_SYNTAX`]); an empty string is the default
    /// view. Unknown or repeated keys are errors.
    pub fn parse(s: &str) -> Result<View, ViewError> {
        let mut v = View::default();
        let mut seen: Vec<&str> = Vec::new();
        for item in s.split(',').map(str::trim) {
            if item.is_empty() && s.trim().is_empty() {
                continue;
            }
            let err = |reason: &str| ViewError { item: item.to_string(), reason: reason.to_string() };
            let (key, value) = item.split_once('=').ok_or_else(|| err("expected KEY=VALUE"))?;
            let (key, value) = (key.trim(), value.trim());
            if seen.contains(&key) {
                return Err(err("key given twice"));
            }
            match key {
                "az" => v.azimuth = parse_finite(value).ok_or_else(|| err("expected degrees"))?,
                "el" => v.elevation = parse_finite(value).ok_or_else(|| err("expected degrees"))?,
                "up" => {
                    v.up = match value {
                        "y" | "Y" => Up::Y,
                        "z" | "Z" => Up::Z,
                        _ => return Err(err("expected y or z")),
                    }
                }
                "zoom" => {
                    v.zoom = parse_finite(value)
                        .filter(|z| *z > 0.0 && *z <= 1000.0)
                        .ok_or_else(|| err("expected a number in (0, 1000]"))?
                }
                "size" => {
                    let (w, h) = value
                        .split_once(['x', 'X'])
                        .and_then(|(w, h)| Some((w.trim().parse::<u32>().ok()?, h.trim().parse::<u32>().ok()?)))
                        .ok_or_else(|| err("expected WIDTHxHEIGHT"))?;
                    if w == 0 || h == 0 || w > MAX_DIM || h > MAX_DIM || w as u64 * h as u64 > MAX_PIXELS {
                        return Err(err("size out of range (1..=8192 a side, at most 4096x4096 pixels)"));
                    }
                    (v.width, v.height) = (w, h);
                }
                "shade" => {
                    v.shading = match value {
                        "flat" => Shading::Flat,
                        "lambert" => Shading::Lambert,
                        _ => return Err(err("expected flat or lambert")),
                    }
                }
                "bg" => v.background = parse_rgb(value).ok_or_else(|| err("expected RRGGBB in hex"))?,
                _ => return Err(err("unknown key (keys: az, el, up, zoom, size, shade, bg)")),
            }
            seen.push(key);
        }
        Ok(v)
    }

    /// Width and height as rendered: clamped to 1..=[`MAX_DIM`].
    fn dims(&self) -> (u32, u32) {
        (self.width.clamp(1, MAX_DIM), self.height.clamp(1, MAX_DIM))
    }
}

impl FromStr for View {
    type Err = ViewError;
    fn from_str(s: &str) -> Result<View, ViewError> {
        View::parse(s)
    }
}

impl fmt::Display for View {
    /// The `--view` string that parses back to this view.
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let [r, g, b] = self.background;
        let shade = match self.shading {
            Shading::Flat => "flat",
            Shading::Lambert => "lambert",
        };
        let up = match self.up {
            Up::Y => "y",
            Up::Z => "z",
        };
        write!(
            f,
            "az={},el={},up={up},zoom={},size={}x{},shade={shade},bg={r:02x}{g:02x}{b:02x}",
            self.azimuth, self.elevation, self.zoom, self.width, self.height
        )
    }
}

fn parse_finite(s: &str) -> Option<f64> {
    s.parse::<f64>().ok().filter(|x| x.is_finite())
}

fn parse_rgb(s: &str) -> Option<[u8; 3]> {
    let s = s.strip_prefix('#').unwrap_or(s);
    if s.len() != 6 || !s.bytes().all(|c| c.is_ascii_hexdigit()) {
        return None;
    }
    let c = |i: usize| u8::from_str_radix(&s[i..i + 2], 16).ok();
    Some([c(0)?, c(2)?, c(4)?])
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// The orthographic camera a [`View`] gives for a set of positions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Camera {
    /// World directions of the screen's right, up, and toward the viewer.
    pub right: [f64; 3],
    pub up: [f64; 3],
    pub toward: [f64; 3],
    /// World point at the image centre (the projected bounding box's centre).
    pub centre: [f64; 3],
    /// Pixels per world unit.
    pub scale: f64,
    pub width: u32,
    pub height: u32,
}

impl Camera {
    /// Frames the bounding box of the finite positions (see the module doc).
    pub fn new(view: &View, positions: &[[f64; 3]]) -> Camera {
        let (width, height) = view.dims();
        let (az, el) = (view.azimuth.to_radians(), view.elevation.to_radians());
        let right = [az.cos(), 0.0, -az.sin()];
        let toward = [az.sin() * el.cos(), el.sin(), az.cos() * el.cos()];
        let up = cross(toward, right);
        // Z up: the Y-up frame turned a quarter about +X (frame (x, y, z) is world (x, -z, y)).
        let (right, up, toward) = match view.up {
            Up::Y => (right, up, toward),
            Up::Z => {
                let turn = |v: [f64; 3]| [v[0], -v[2], v[1]];
                (turn(right), turn(up), turn(toward))
            }
        };
        let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
        for p in positions.iter().filter(|p| p.iter().all(|c| c.is_finite())) {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        if lo[0] > hi[0] {
            (lo, hi) = ([0.0; 3], [0.0; 3]);
        }
        // The box's centre and half-extents (halved before subtracting: no overflow), and the
        // half-extents of its projection on the screen axes.
        let centre = [0, 1, 2].map(|k| lo[k] / 2.0 + hi[k] / 2.0);
        let half = [0, 1, 2].map(|k| hi[k] / 2.0 - lo[k] / 2.0);
        let (hx, hy) =
            ((0..3).map(|k| right[k].abs() * half[k]).sum::<f64>(), (0..3).map(|k| up[k].abs() * half[k]).sum::<f64>());
        let units_per_pixel = (hx / width as f64).max(hy / height as f64) * 2.0;
        let zoom = if view.zoom.is_finite() && view.zoom > 0.0 { view.zoom } else { 1.0 };
        let scale = if units_per_pixel > 0.0 && units_per_pixel.is_finite() {
            FILL * zoom / units_per_pixel
        } else {
            FILL * zoom * width.min(height) as f64
        };
        Camera { right, up, toward, centre, scale, width, height }
    }

    /// A world point in pixels: x right, y down from the image's top-left corner (pixel (i, j) has
    /// its centre at (i + 0.5, j + 0.5)), and depth (world units; larger is nearer the viewer).
    pub fn project(&self, p: [f64; 3]) -> [f64; 3] {
        let d = sub(p, self.centre);
        [
            self.width as f64 / 2.0 + dot(d, self.right) * self.scale,
            self.height as f64 / 2.0 - dot(d, self.up) * self.scale,
            dot(d, self.toward),
        ]
    }
}

/// One covered pixel of one triangle, before the depth test.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fragment {
    pub x: u32,
    pub y: u32,
    /// Index into the triangle list.
    pub triangle: usize,
    /// Depth at the pixel centre (larger is nearer).
    pub depth: f64,
    /// The triangle faces the viewer (counter-clockwise as seen).
    pub front: bool,
}

/// What a render did with its input.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct RenderStats {
    pub triangles: u64,
    /// Triangles with a vertex id past the positions (skipped).
    pub bad_index: u64,
    /// Triangles with a non-finite coordinate or a vertex beyond the [`GUARD_BAND`] (skipped).
    pub outside: u64,
    /// Triangles seen edge-on (zero area after snapping: they cover nothing).
    pub edge_on: u64,
    pub front: u64,
    pub back: u64,
    /// Fragments produced (before the depth test).
    pub fragments: u64,
    /// Pixels showing a triangle.
    pub covered: u64,
}

impl RenderStats {
    /// Triangles not drawn because they could not be (bad id, outside).
    pub fn skipped(&self) -> u64 {
        self.bad_index + self.outside
    }
}

/// Visits every covered pixel of every triangle (no depth test), with the fill rule of the module doc.
pub fn rasterize(
    positions: &[[f64; 3]],
    triangles: &[[u32; 3]],
    view: &View,
    mut visit: impl FnMut(&Fragment),
) -> RenderStats {
    let cam = Camera::new(view, positions);
    let projected: Vec<[f64; 3]> = positions.iter().map(|&p| cam.project(p)).collect();
    let mut stats = RenderStats { triangles: triangles.len() as u64, ..Default::default() };
    let one = 1i64 << SUBPIXEL_BITS;
    let half = one / 2;
    let (w, h) = (cam.width as i64, cam.height as i64);
    for (ti, t) in triangles.iter().enumerate() {
        let at = |v: u32| projected.get(v as usize).copied();
        let (Some(p0), Some(p1), Some(p2)) = (at(t[0]), at(t[1]), at(t[2])) else {
            stats.bad_index += 1;
            continue;
        };
        let p = [p0, p1, p2];
        let ok = |c: f64, extent: i64| c.is_finite() && c >= -GUARD_BAND && c <= extent as f64 + GUARD_BAND;
        if !p.iter().all(|q| ok(q[0], w) && ok(q[1], h) && q[2].is_finite()) {
            stats.outside += 1;
            continue;
        }
        let snap = |q: &[f64; 3]| ((q[0] * one as f64).round() as i64, (q[1] * one as f64).round() as i64, q[2]);
        let (a, mut b, mut c) = (snap(&p[0]), snap(&p[1]), snap(&p[2]));
        let mut area = (b.0 - a.0) * (c.1 - a.1) - (b.1 - a.1) * (c.0 - a.0);
        if area == 0 {
            stats.edge_on += 1;
            continue;
        }
        // y points down: a triangle counter-clockwise as seen has negative area here. Reorder to
        // positive area (clockwise on screen), where the interior has all edge functions positive.
        let front = area < 0;
        if front {
            std::mem::swap(&mut b, &mut c);
            area = -area;
            stats.front += 1;
        } else {
            stats.back += 1;
        }
        let x_lo = (a.0.min(b.0).min(c.0) - half + one - 1).div_euclid(one).max(0);
        let x_hi = (a.0.max(b.0).max(c.0) - half).div_euclid(one).min(w - 1);
        let y_lo = (a.1.min(b.1).min(c.1) - half + one - 1).div_euclid(one).max(0);
        let y_hi = (a.1.max(b.1).max(c.1) - half).div_euclid(one).min(h - 1);
        if x_lo > x_hi || y_lo > y_hi {
            continue;
        }
        // Edge u->v: E(p) = (v - u) x (p - u); the weight of the vertex opposite the edge.
        // Top-left rule: an edge going up, or a horizontal one going right, owns its pixel centres;
        // a centre on any other edge is outside (bias -1 on the integer edge value).
        let edge = |u: (i64, i64, f64), v: (i64, i64, f64)| {
            let (dx, dy) = (v.0 - u.0, v.1 - u.1);
            let owned = dy < 0 || (dy == 0 && dx > 0);
            let (px, py) = (x_lo * one + half, y_lo * one + half);
            let e0 = dx * (py - u.1) - dy * (px - u.0) - if owned { 0 } else { 1 };
            (e0, -dy * one, dx * one)
        };
        let (e_a, e_b, e_c) = (edge(b, c), edge(c, a), edge(a, b));
        let inv = 1.0 / area as f64;
        let mut rows = (e_a.0, e_b.0, e_c.0);
        for y in y_lo..=y_hi {
            let (mut wa, mut wb, mut wc) = rows;
            for x in x_lo..=x_hi {
                if (wa | wb | wc) >= 0 {
                    // The weights keep the fill-rule bias: one unit of area in 2^16 per pixel².
                    // Normalised weights first: a convex combination of finite depths is never NaN.
                    let depth = (wa as f64 * inv) * a.2 + (wb as f64 * inv) * b.2 + (wc as f64 * inv) * c.2;
                    let depth = if depth.is_nan() { f64::MIN } else { depth };
                    stats.fragments += 1;
                    visit(&Fragment { x: x as u32, y: y as u32, triangle: ti, depth, front });
                }
                (wa, wb, wc) = (wa + e_a.1, wb + e_b.1, wc + e_c.1);
            }
            rows = (rows.0 + e_a.2, rows.1 + e_b.2, rows.2 + e_c.2);
        }
    }
    stats
}

/// An 8-bit RGB picture, rows top to bottom.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Image {
    pub width: u32,
    pub height: u32,
    /// `width * height * 3` bytes.
    pub rgb: Vec<u8>,
}

impl Image {
    pub fn filled(width: u32, height: u32, colour: [u8; 3]) -> Image {
        Image { width, height, rgb: colour.repeat(width as usize * height as usize) }
    }

    /// The colour at (x, y); panics outside the image.
    pub fn pixel(&self, x: u32, y: u32) -> [u8; 3] {
        assert!(x < self.width && y < self.height, "pixel ({x}, {y}) outside {}x{}", self.width, self.height);
        let i = (y as usize * self.width as usize + x as usize) * 3;
        [self.rgb[i], self.rgb[i + 1], self.rgb[i + 2]]
    }
}

/// The colour of a triangle: flat, or Lambert with its face normal turned toward the viewer.
fn shade(view: &View, cam: &Camera, p: [[f64; 3]; 3], front: bool) -> [u8; 3] {
    let base = if front { FRONT_COLOUR } else { BACK_COLOUR };
    if view.shading == Shading::Flat {
        return base;
    }
    let n = cross(sub(p[1], p[0]), sub(p[2], p[0]));
    let nc = [dot(n, cam.right), dot(n, cam.up), dot(n, cam.toward)];
    let len = dot(nc, nc).sqrt();
    let l_len = dot(LIGHT, LIGHT).sqrt();
    let lambert = if len > 0.0 && len.is_finite() {
        // The side the viewer sees: a back face is lit on its inside.
        let side = if front { 1.0 } else { -1.0 };
        (side * dot(nc, LIGHT) / (len * l_len)).max(0.0)
    } else {
        1.0
    };
    let k = AMBIENT + DIFFUSE * lambert;
    base.map(|c| (c as f64 * k).round().clamp(0.0, 255.0) as u8)
}

/// Renders the triangles over `positions` (see the module doc); out-of-range ids are skipped.
pub fn render(positions: &[[f64; 3]], triangles: &[[u32; 3]], view: &View) -> Image {
    render_with_stats(positions, triangles, view).0
}

/// [`render`], with what it did.
pub fn render_with_stats(positions: &[[f64; 3]], triangles: &[[u32; 3]], view: &View) -> (Image, RenderStats) {
    let cam = Camera::new(view, positions);
    let (w, h) = (cam.width as usize, cam.height as usize);
    let mut img = Image::filled(cam.width, cam.height, view.background);
    let mut zbuf = vec![f64::NEG_INFINITY; w * h];
    // The colour of the triangle being rasterized, recomputed when the triangle changes.
    let mut current: Option<(usize, [u8; 3])> = None;
    let mut stats = rasterize(positions, triangles, view, |f| {
        let i = f.y as usize * w + f.x as usize;
        if f.depth <= zbuf[i] {
            return;
        }
        zbuf[i] = f.depth;
        let colour = match current {
            Some((t, c)) if t == f.triangle => c,
            _ => {
                // rasterize only visits triangles whose ids are all in range.
                let p = triangles[f.triangle].map(|v| positions[v as usize]);
                let c = shade(view, &cam, p, f.front);
                current = Some((f.triangle, c));
                c
            }
        };
        img.rgb[i * 3..i * 3 + 3].copy_from_slice(&colour);
    });
    stats.covered = zbuf.iter().filter(|z| **z > f64::NEG_INFINITY).count() as u64;
    (img, stats)
}

/// The image as PNG bytes (8-bit RGB, fixed compression settings, no time or text chunks): the same
/// image always gives the same bytes.
///
/// # Panics
/// If a dimension is 0 or `rgb` is not `width * height * 3` bytes ([`render`]'s images never are).
pub fn encode_png(img: &Image) -> Vec<u8> {
    let mut out = Vec::with_capacity(img.rgb.len() / 4 + 1024);
    {
        let mut enc = png::Encoder::new(&mut out, img.width, img.height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(png::Compression::Balanced);
        let mut w = enc.write_header().expect("PNG header of a valid image");
        w.write_image_data(&img.rgb).expect("PNG data of a valid image");
        w.finish().expect("PNG end");
    }
    out
}

// ---------------------------------------------------------------------------------------------------
// Streams to scenes

/// What to draw: positions in stream order and the live triangles.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scene {
    pub positions: Vec<[f64; 3]>,
    pub triangles: Vec<[u32; 3]>,
    /// Face commands with their status bit set (not drawn).
    pub deleted: u64,
}

#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error(transparent)]
    Stream(#[from] sw::StreamError),
    #[error(transparent)]
    Format(#[from] sw::FormatError),
    #[error(transparent)]
    Config(#[from] rtl_model::ConfigError),
    #[error("the hardware model stopped: {0}")]
    Model(rtl_model::ErrorInfo),
    #[error("the hardware model did not finish the stream")]
    Unfinished,
}

/// The golden decoder's picture: its mesh's positions and live triangles.
pub fn golden_scene(bytes: &[u8]) -> Result<Scene, SceneError> {
    let d = sw::decode_all(bytes)?;
    Ok(Scene { positions: d.mesh.positions, triangles: d.mesh.triangles, deleted: d.stats.deleted })
}

/// The cycle model's picture: the triangles it emitted (deleted ones are suppressed at its output) over
/// the vertex records it emitted, dequantized on the header's grid. A vertex without a record has a
/// non-finite position (its triangles are skipped).
pub fn model_scene(cfg: &rtl_model::Config, bytes: &[u8]) -> Result<Scene, SceneError> {
    let h = sw::Header::parse(bytes)?;
    let run = rtl_model::simulate(cfg, bytes, true)?;
    if let Some(e) = run.error {
        return Err(SceneError::Model(e));
    }
    if !run.done {
        return Err(SceneError::Unfinished);
    }
    let step = h.step();
    let mut positions = vec![[f64::NAN; 3]; h.vertex_count as usize];
    for r in &run.vertices {
        if let Some(p) = positions.get_mut(r.index as usize) {
            *p = [0, 1, 2].map(|k| sw::format::dequantize(r.q[k], h.bbox_min[k], step));
        }
    }
    let triangles = run.triangles.iter().filter(|t| !t.deleted).map(|t| t.v).collect();
    let deleted = (run.suppressed.len() + run.triangles.iter().filter(|t| t.deleted).count()) as u64;
    Ok(Scene { positions, triangles, deleted })
}

/// Whose triangles a picture shows.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Source {
    /// The golden decoder (sw).
    #[default]
    Golden,
    /// The cycle model of the hardware decoder, with its own vertex records.
    Model,
}

/// The PNG of the triangles of `bytes` as `source` emits them (the model with the default
/// configuration), drawn with `view` or the default one.
pub fn stream_png(bytes: &[u8], source: Source, view: Option<&View>) -> Result<Vec<u8>, SceneError> {
    let scene = match source {
        Source::Golden => golden_scene(bytes),
        Source::Model => model_scene(&rtl_model::Config::default(), bytes),
    }?;
    let v = view.cloned().unwrap_or_default();
    Ok(encode_png(&render(&scene.positions, &scene.triangles, &v)))
}
