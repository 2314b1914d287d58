//! The software rasterizer behind `cde render`: coverage against analytic point-in-triangle tests, the
//! fill rule on shared edges and vertices, the z-buffer, deleted faces as holes, golden and model
//! renders byte for byte, deterministic PNGs.

use std::collections::HashMap;
use testbench::render::{
    self, encode_png, golden_scene, model_scene, rasterize, render, render_with_stats, Camera, Image, Shading, View,
    BACK_COLOUR, FRONT_COLOUR,
};

fn front_view(w: u32, h: u32) -> View {
    View { azimuth: 0.0, elevation: 0.0, width: w, height: h, shading: Shading::Flat, ..View::default() }
}

/// Fragments per pixel of a rasterization.
fn hits(positions: &[[f64; 3]], triangles: &[[u32; 3]], view: &View) -> HashMap<(u32, u32), Vec<usize>> {
    let mut m: HashMap<(u32, u32), Vec<usize>> = HashMap::new();
    rasterize(positions, triangles, view, |f| m.entry((f.x, f.y)).or_default().push(f.triangle));
    m
}

/// Signed distance-like edge values of pixel centre `p` against the projected triangle: all positive
/// inside (either winding), and the smallest distance in pixels to an edge line.
fn inside_analytic(t: [[f64; 3]; 3], p: (f64, f64)) -> (bool, f64) {
    let e = |a: [f64; 3], b: [f64; 3]| {
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        ((p.0 - a[0]) * dy - (p.1 - a[1]) * dx) / (dx * dx + dy * dy).sqrt()
    };
    let w = [e(t[0], t[1]), e(t[1], t[2]), e(t[2], t[0])];
    let inside = w.iter().all(|&x| x > 0.0) || w.iter().all(|&x| x < 0.0);
    (inside, w.iter().map(|x| x.abs()).fold(f64::INFINITY, f64::min))
}

#[test]
fn framing_is_the_documented_one() {
    // Box x 0..1, y 0..0.8 into 100x80 at FILL 0.9: 90 pixels per unit, centred.
    let pos = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.3, 0.8, 0.0]];
    let cam = Camera::new(&front_view(100, 80), &pos);
    assert!((cam.scale - 90.0).abs() < 1e-9, "{}", cam.scale);
    for (p, want) in pos.iter().zip([[5.0, 76.0], [95.0, 76.0], [32.0, 4.0]]) {
        let q = cam.project(*p);
        assert!((q[0] - want[0]).abs() < 1e-9 && (q[1] - want[1]).abs() < 1e-9, "{p:?} -> {q:?}, want {want:?}");
    }
    // Zoom 2 doubles the scale; the default 3/4 view frames the box's projection, so every corner of
    // a unit cube lands inside the image.
    let cam2 = Camera::new(&View { zoom: 2.0, ..front_view(100, 80) }, &pos);
    assert!((cam2.scale - 180.0).abs() < 1e-9);
    let cube: Vec<[f64; 3]> = (0..8).map(|i| [(i & 1) as f64, (i >> 1 & 1) as f64, (i >> 2 & 1) as f64]).collect();
    let v = View::default();
    let cam = Camera::new(&v, &cube);
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for c in &cube {
        let q = cam.project(*c);
        (x0, x1, y0, y1) = (x0.min(q[0]), x1.max(q[0]), y0.min(q[1]), y1.max(q[1]));
    }
    assert!(x0 >= 0.0 && y0 >= 0.0 && x1 <= v.width as f64 && y1 <= v.height as f64);
    let fill = ((x1 - x0) / v.width as f64).max((y1 - y0) / v.height as f64);
    assert!((fill - render::FILL).abs() < 1e-9, "{fill}");
    assert!(((x0 + x1) / 2.0 - 400.0).abs() < 1e-9 && ((y0 + y1) / 2.0 - 300.0).abs() < 1e-9);
    // Z up: +Z is up on screen, azimuth 0 looks along +Y with +X to the right.
    let cam = Camera::new(&View { up: render::Up::Z, ..front_view(100, 100) }, &cube);
    assert_eq!((cam.right, cam.up), ([1.0, 0.0, 0.0], [0.0, 0.0, 1.0]));
    assert!(cam.toward[1] < -0.999, "{:?}", cam.toward);
}

#[test]
fn single_triangle_covers_the_analytic_pixels() {
    let pos = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.3, 0.8, 0.0]];
    let view = front_view(100, 80);
    let cam = Camera::new(&view, &pos);
    let t = pos.map(|p| cam.project(p));
    for (tri, colour) in [([0u32, 1, 2], FRONT_COLOUR), ([0, 2, 1], BACK_COLOUR)] {
        let img = render(&pos, &[tri], &view);
        let h = hits(&pos, &[tri], &view);
        let mut expected = 0;
        let mut near = 0;
        for y in 0..80 {
            for x in 0..100 {
                let (inside, dist) = inside_analytic(t, (x as f64 + 0.5, y as f64 + 0.5));
                if dist < 1e-3 {
                    near += 1; // a tie at a pixel centre: the fill rule decides (tested below)
                    continue;
                }
                expected += inside as usize;
                assert_eq!(h.contains_key(&(x, y)), inside, "pixel ({x}, {y}) of {tri:?}");
                assert_eq!(img.pixel(x, y), if inside { colour } else { view.background }, "pixel ({x}, {y})");
            }
        }
        assert_eq!(near, 0, "no pixel centre lies on this triangle's edges");
        assert_eq!(h.len(), expected);
        // The area is 90 x 72 / 2 pixels.
        assert!((expected as f64 - 3240.0).abs() < 60.0, "{expected}");
        // Located where it should be: the apex row is near y = 4, the base near y = 76.
        let ys: Vec<u32> = h.keys().map(|k| k.1).collect();
        assert_eq!((*ys.iter().min().unwrap(), *ys.iter().max().unwrap()), (5, 75));
    }
}

/// Zoom that makes the scale exactly `px_per_unit` for a unit box in an `n` x `n` image.
fn zoom_for(px_per_unit: f64, n: u32) -> f64 {
    px_per_unit / (render::FILL * n as f64)
}

#[test]
fn fill_rule_on_pixel_centres() {
    // A unit square onto pixel centres 10.5 .. 90.5 (101 x 101 image, 80 pixels per unit): its left
    // and top edges own their centres, the right and bottom ones do not; the diagonal runs through
    // centres too. Both splits, both windings: 80 x 80 pixels, each exactly once.
    let pos = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, 0.0]];
    let view = View { zoom: zoom_for(80.0, 101), ..front_view(101, 101) };
    let cam = Camera::new(&view, &pos);
    assert!((cam.project(pos[0])[0] - 10.5).abs() < 1e-9 && (cam.project(pos[2])[1] - 10.5).abs() < 1e-9);
    let splits: [[[u32; 3]; 2]; 4] =
        [[[0, 1, 2], [0, 2, 3]], [[0, 1, 3], [1, 2, 3]], [[0, 2, 1], [0, 3, 2]], [[0, 3, 1], [1, 3, 2]]];
    for tris in splits {
        let h = hits(&pos, &tris, &view);
        assert!(h.values().all(|v| v.len() == 1), "{tris:?}: a pixel drawn twice");
        assert_eq!(h.len(), 6400, "{tris:?}");
        for (x, y) in h.keys() {
            assert!((10..90).contains(x) && (10..90).contains(y), "{tris:?}: ({x}, {y})");
        }
        // The diagonal's centres go to one side only: about half each.
        let per: Vec<usize> = (0..2).map(|i| h.values().filter(|v| v[0] == i).count()).collect();
        assert!(per.iter().all(|&n| (3150..=3250).contains(&n)), "{tris:?}: {per:?}");
    }
}

#[test]
fn fan_around_a_pixel_centre_covers_each_pixel_once() {
    // Seven triangles around a vertex that projects onto a pixel centre, edges at awkward angles.
    let n = 7;
    let mut pos = vec![[0.0, 0.0, 0.0]];
    for i in 0..n {
        let a = std::f64::consts::TAU * i as f64 / n as f64 + 0.1;
        pos.push([a.cos(), a.sin(), 0.0]);
    }
    // Pin the box to -1..1 so that the centre vertex lands on (50.5, 50.5).
    pos.push([-1.0, -1.0, 0.0]);
    pos.push([1.0, 1.0, 0.0]);
    let tris: Vec<[u32; 3]> = (0..n).map(|i| [0, 1 + i, 1 + (i + 1) % n]).collect();
    let view = front_view(101, 101);
    let cam = Camera::new(&view, &pos);
    assert!((cam.project(pos[0])[0] - 50.5).abs() < 1e-9);
    let h = hits(&pos, &tris, &view);
    assert!(h.values().all(|v| v.len() == 1), "a pixel drawn twice");
    assert_eq!(h.get(&(50, 50)).map(Vec::len), Some(1), "the centre pixel belongs to exactly one triangle");
    // No gap: every centre strictly inside the heptagon is covered.
    let proj: Vec<[f64; 3]> = pos.iter().map(|p| cam.project(*p)).collect();
    let mut inside = 0;
    for y in 0..101u32 {
        for x in 0..101u32 {
            if !outside_rim(&proj[1..=n as usize], (x as f64 + 0.5, y as f64 + 0.5)) {
                inside += 1;
                assert!(h.contains_key(&(x, y)), "gap at ({x}, {y})");
            }
        }
    }
    assert!(inside > 5000, "{inside}");
}

/// Within 1e-3 pixels of the polygon's outer boundary (the rim), or outside it.
fn outside_rim(rim: &[[f64; 3]], c: (f64, f64)) -> bool {
    (0..rim.len()).any(|i| {
        let (a, b) = (rim[i], rim[(i + 1) % rim.len()]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        // Counter-clockwise in the world, with y down on screen: inside is negative.
        let d = (dx * (c.1 - a[1]) - dy * (c.0 - a[0])) / (dx * dx + dy * dy).sqrt();
        d > -1e-3
    })
}

#[test]
fn grid_seen_at_an_angle_has_no_gaps_or_overlaps() {
    let mesh = sw::generate::grid_with_holes(7, 5, 0, 1);
    for (az, el) in [(0.0, 0.0), (23.0, 31.0), (-50.0, 10.0), (180.0, -35.0), (10.0, 80.0)] {
        let view =
            View { azimuth: az, elevation: el, width: 160, height: 120, shading: Shading::Flat, ..View::default() };
        let h = hits(&mesh.positions, &mesh.triangles, &view);
        assert!(h.values().all(|v| v.len() == 1), "az {az} el {el}: a pixel drawn twice");
        let cam = Camera::new(&view, &mesh.positions);
        let corners: Vec<[f64; 3]> = [[0.0, 0.0, 0.0], [7.0, 0.0, 0.0], [7.0, 5.0, 0.0], [0.0, 5.0, 0.0]]
            .iter()
            .map(|p| cam.project(*p))
            .collect();
        let mut inside = 0;
        for y in 0..120u32 {
            for x in 0..160u32 {
                let c = (x as f64 + 0.5, y as f64 + 0.5);
                // The projected rectangle is a parallelogram: inside when all edge values agree in sign.
                let w: Vec<f64> = (0..4)
                    .map(|i| {
                        let (a, b) = (corners[i], corners[(i + 1) % 4]);
                        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
                        (dx * (c.1 - a[1]) - dy * (c.0 - a[0])) / (dx * dx + dy * dy).sqrt()
                    })
                    .collect();
                let strictly = w.iter().all(|&d| d > 1e-3) || w.iter().all(|&d| d < -1e-3);
                if strictly {
                    inside += 1;
                    assert!(h.contains_key(&(x, y)), "az {az} el {el}: gap at ({x}, {y})");
                }
            }
        }
        assert!(inside > 1000, "az {az} el {el}: the grid fills a good part of the image ({inside})");
    }
}

#[test]
fn near_triangle_hides_far_one_in_either_order() {
    // A front-facing triangle and a back-facing one overlap; each in turn is nearer (z = 1).
    let near_front =
        [[0.0, 0.0, 1.0], [1.0, 0.0, 1.0], [0.0, 1.0, 1.0], [0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0]];
    let near_back = near_front.map(|p| [p[0], p[1], 1.0 - p[2]]);
    let tris = [[0u32, 1, 2], [3, 4, 5]];
    let view = front_view(64, 64);
    let cam = Camera::new(&view, &near_front);
    // A pixel inside both projections: world (0.3, 0.45).
    let p = cam.project([0.3, 0.45, 0.0]);
    let (x, y) = (p[0] as u32, p[1] as u32);
    for (pos, want) in [(near_front, FRONT_COLOUR), (near_back, BACK_COLOUR)] {
        for order in [tris, [tris[1], tris[0]]] {
            let img = render(&pos, &order, &view);
            assert_eq!(img.pixel(x, y), want, "{order:?}");
        }
    }
}

#[test]
fn out_of_range_ids_and_bad_positions_are_skipped_and_counted() {
    let pos = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [f64::NAN, 0.0, 0.0]];
    let tris = [[0u32, 1, 2], [0, 1, 99], [u32::MAX, 0, 1], [0, 1, 3], [0, 0, 1]];
    let (img, s) = render_with_stats(&pos, &tris, &View::default());
    assert_eq!((s.triangles, s.bad_index, s.outside, s.edge_on, s.front), (5, 2, 1, 1, 1));
    assert_eq!(s.skipped(), 3);
    assert!(s.covered > 0 && img.rgb.len() == 800 * 600 * 3);
    // Nothing at all, or only bad triangles: a background picture, no panic.
    let empty = render(&[], &[[0, 1, 2]], &View::default());
    assert!(empty.rgb.chunks(3).all(|c| c == View::default().background));
}

#[test]
fn png_is_deterministic_and_decodes_to_the_image() {
    let mesh = sw::generate::torus_with_holes(24, 12, 3, 2);
    let view = View::default();
    let a = encode_png(&render(&mesh.positions, &mesh.triangles, &view));
    let b = encode_png(&render(&mesh.positions, &mesh.triangles, &view));
    assert_eq!(a, b);
    let img = render(&mesh.positions, &mesh.triangles, &view);
    let dec = png::Decoder::new(std::io::Cursor::new(&a));
    let mut reader = dec.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height, info.color_type), (800, 600, png::ColorType::Rgb));
    assert_eq!(&buf[..info.buffer_size()], &img.rgb[..]);
    // Lambert shading varies over the torus; both sides of the holes show.
    let colours: std::collections::HashSet<&[u8]> = img.rgb.chunks(3).collect();
    assert!(colours.len() > 20, "{}", colours.len());
}

/// A small edited stream: an 8 x 6 grid with one face deleted (and the unedited one, same ids).
fn edited_grid() -> (Vec<u8>, Vec<u8>, [u32; 3]) {
    let mesh = sw::generate::grid_with_holes(8, 6, 0, 1);
    let opts = sw::EncodeOptions { status_bits: true, ..Default::default() };
    let plain = sw::compress(&mesh, &opts).unwrap().bytes;
    let decoded = sw::decode_all(&plain).unwrap();
    let victim = decoded.mesh.triangles[decoded.mesh.triangles.len() / 2];
    let mut s = sw::edit::Session::open(&plain, sw::edit::EditOptions::default()).unwrap();
    s.delete_face(victim[0], victim[1], victim[2]).unwrap();
    (plain, s.bytes().to_vec(), victim)
}

#[test]
fn deleted_face_leaves_a_hole() {
    let (plain, edited, victim) = edited_grid();
    let before = golden_scene(&plain).unwrap();
    let after = golden_scene(&edited).unwrap();
    assert_eq!((before.deleted, after.deleted), (0, 1));
    assert_eq!(before.positions, after.positions);
    let view = front_view(200, 150);
    let a = render(&before.positions, &before.triangles, &view);
    let b = render(&after.positions, &after.triangles, &view);
    let hole = hits(&after.positions, &[victim], &view);
    assert!(hole.len() > 100, "{}", hole.len());
    for y in 0..150 {
        for x in 0..200 {
            if hole.contains_key(&(x, y)) {
                assert_eq!(a.pixel(x, y), FRONT_COLOUR, "({x}, {y}) before the edit");
                assert_eq!(b.pixel(x, y), view.background, "({x}, {y}) is in the hole");
            } else {
                assert_eq!(a.pixel(x, y), b.pixel(x, y), "({x}, {y}) changed outside the deleted face");
            }
        }
    }
}

#[test]
fn golden_and_model_renders_are_identical() {
    let (plain, edited, _) = edited_grid();
    // And a closed-ish mesh with several deletions, in the default 3/4 Lambert view.
    let torus = sw::generate::torus_with_holes(20, 10, 2, 5);
    let tbytes = sw::compress(&torus, &sw::EncodeOptions { status_bits: true, ..Default::default() }).unwrap().bytes;
    let td = sw::decode_all(&tbytes).unwrap();
    let mut s = sw::edit::Session::open(&tbytes, sw::edit::EditOptions::default()).unwrap();
    for t in td.mesh.triangles.iter().step_by(17).take(6) {
        s.delete_face(t[0], t[1], t[2]).unwrap();
    }
    let tedited = s.bytes().to_vec();
    let cfg = rtl_model::Config::default();
    for (name, bytes, view) in [
        ("grid", &plain, front_view(200, 150)),
        ("edited grid", &edited, front_view(200, 150)),
        ("edited torus", &tedited, View::default()),
        (
            "edited torus, flat, from below",
            &tedited,
            View { elevation: -60.0, shading: Shading::Flat, ..View::default() },
        ),
    ] {
        let g = golden_scene(bytes).unwrap();
        let m = model_scene(&cfg, bytes).unwrap();
        assert_eq!(g.deleted, m.deleted, "{name}");
        assert_eq!(g.triangles, m.triangles, "{name}");
        let gp = encode_png(&render(&g.positions, &g.triangles, &view));
        let mp = encode_png(&render(&m.positions, &m.triangles, &view));
        assert!(gp == mp, "{name}: golden and model PNGs differ");
    }
    assert_eq!(model_scene(&cfg, &tedited).unwrap().deleted, 6);
    // A corrupt stream is an error, not a picture.
    let mut bad = edited.clone();
    let n = bad.len();
    bad[n - 10] ^= 0x55;
    assert!(golden_scene(&bad).is_err());
    assert!(model_scene(&cfg, &bad).is_err());
}

#[test]
fn view_strings() {
    let v: View = "az=30,el=-20,up=z,zoom=1.5,size=640x480,shade=flat,bg=#ffffff".parse().unwrap();
    assert_eq!(v.up, render::Up::Z);
    assert_eq!((v.azimuth, v.elevation, v.zoom, v.width, v.height), (30.0, -20.0, 1.5, 640, 480));
    assert_eq!((v.shading, v.background), (Shading::Flat, [255, 255, 255]));
    assert_eq!(View::parse(&v.to_string()).unwrap(), v);
    assert_eq!(View::parse("").unwrap(), View::default());
    assert_eq!(View::parse(" az = 10 , shade=lambert ").unwrap().azimuth, 10.0);
    for bad in [
        "foo=1",
        "az",
        "az=north",
        "az=1,az=2",
        "zoom=0",
        "zoom=-1",
        "zoom=inf",
        "size=0x10",
        "size=10000x10",
        "size=5000x5000",
        "size=640",
        "shade=phong",
        "up=x",
        "bg=12345",
        "bg=zzzzzz",
        "az=1,",
    ] {
        let e = View::parse(bad).unwrap_err();
        assert!(e.to_string().starts_with("bad view item"), "{bad}: {e}");
    }
    assert!(View::parse("el=1,colour=red").unwrap_err().to_string().contains("unknown key"));
}

#[test]
fn zero_sized_or_odd_views_do_not_panic() {
    let mesh = sw::generate::grid_with_holes(3, 3, 0, 1);
    let img =
        render(&mesh.positions, &mesh.triangles, &View { width: 0, height: 0, zoom: f64::NAN, ..View::default() });
    assert_eq!((img.width, img.height), (1, 1));
    assert!(!encode_png(&img).is_empty());
    // Zoomed far in: triangles beyond the guard band are skipped, the rest still draw.
    let (_, s) = render_with_stats(&mesh.positions, &mesh.triangles, &View { zoom: 1000.0, ..View::default() });
    assert_eq!(s.bad_index, 0);
    // Coordinates near the largest float: framed and drawn like any other triangle.
    let huge = [[-1e308, 0.0, 0.0], [1e308, 0.0, 0.0], [0.0, 1e308, 1e308]];
    let (img, s) = render_with_stats(&huge, &[[0, 1, 2]], &View::default());
    assert_eq!((s.outside, s.front), (0, 1));
    assert!(s.covered > 10_000 && img != Image::filled(800, 600, View::default().background), "{s:?}");
}

/// Renders a stream to a PNG for looking at: CDE_RENDER_IN=x.bft CDE_RENDER_OUT=x.png
/// [CDE_RENDER_FROM=model] [CDE_RENDER_VIEW=...] cargo test -p testbench --test render -- --ignored
#[test]
#[ignore]
fn render_file_from_env() {
    let (Ok(input), Ok(output)) = (std::env::var("CDE_RENDER_IN"), std::env::var("CDE_RENDER_OUT")) else {
        eprintln!("set CDE_RENDER_IN and CDE_RENDER_OUT");
        return;
    };
    let bytes = std::fs::read(&input).unwrap();
    let view = View::parse(&std::env::var("CDE_RENDER_VIEW").unwrap_or_default()).unwrap();
    let scene = match std::env::var("CDE_RENDER_FROM").as_deref() {
        Ok("model") => model_scene(&rtl_model::Config::default(), &bytes).unwrap(),
        _ => golden_scene(&bytes).unwrap(),
    };
    let t = std::time::Instant::now();
    let (img, s) = render_with_stats(&scene.positions, &scene.triangles, &view);
    eprintln!("{s:?} in {:?}", t.elapsed());
    std::fs::write(&output, encode_png(&img)).unwrap();
}

#[test]
fn cde_render_end_to_end() {
    let dir = std::env::temp_dir().join(format!("cde-render-cli-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let (_, edited, _) = edited_grid();
    let input = dir.join("edited.bft");
    std::fs::write(&input, &edited).unwrap();
    let cde = |args: &[&str]| {
        std::process::Command::new(env!("CARGO_BIN_EXE_cde")).arg("render").args(args).output().unwrap()
    };
    let arg = |p: &std::path::Path| p.to_str().unwrap().to_string();
    let (g, m) = (dir.join("g.png"), dir.join("m.png"));
    let view = "az=0,el=0,size=200x150,shade=flat";
    let out = cde(&[&arg(&input), "-o", &arg(&g), "--view", view]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let line = String::from_utf8(out.stdout).unwrap();
    assert!(
        line.contains("golden decoder") && line.contains("1 deleted faces left out") && line.lines().count() == 1,
        "{line}"
    );
    let out = cde(&[&arg(&input), "-o", &arg(&m), "--from", "model", "--view", view]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let (gb, mb) = (std::fs::read(&g).unwrap(), std::fs::read(&m).unwrap());
    assert!(gb == mb, "golden and model PNGs differ");
    let scene = golden_scene(&edited).unwrap();
    assert!(gb == encode_png(&render(&scene.positions, &scene.triangles, &View::parse(view).unwrap())));
    // Errors: one line naming the problem, exit 1, nothing written.
    let bad = dir.join("bad.png");
    for (args, needle) in [
        (vec![arg(&input), "-o".into(), arg(&bad), "--view".into(), "az=1,tilt=2".into()], "unknown key"),
        (vec![arg(&dir.join("missing.bft")), "-o".into(), arg(&bad)], "cannot read"),
        (
            vec![arg(&input), "-o".into(), arg(&bad), "--from".into(), "model".into(), "--config".into(), arg(&input)],
            "cannot read",
        ),
    ] {
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        let out = cde(&args);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(1), "{args:?}: {err}");
        assert!(
            err.starts_with("cde: ") && err.contains(needle) && err.trim_end().lines().count() == 1,
            "{args:?}: {err}"
        );
        assert!(!bad.exists());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
