//! Locates the real test meshes: `$CDE_MESHES`, else `../shared/meshes` beside the workspace; and
//! the glTF files: `$CDE_GLTF`, else `gltf` beside the mesh directory (`../shared/gltf`).
//! Under `CI=true` a missing set is an error; elsewhere callers may skip with a printed reason.

use std::path::{Path, PathBuf};

/// The mesh directory, or why there is none.
pub fn meshes_dir() -> Result<PathBuf, String> {
    let dir = match std::env::var_os("CDE_MESHES") {
        Some(d) => PathBuf::from(d),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/meshes"),
    };
    if dir.is_dir() {
        Ok(dir)
    } else {
        Err(format!("real meshes not found at {} (set CDE_MESHES)", dir.display()))
    }
}

/// Every mesh file under the directory (PLY/OBJ/OFF, optionally .gz), sorted by path.
pub fn mesh_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else { continue };
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else if is_mesh_name(&p.to_string_lossy()) {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

/// Whether `name` is a mesh file the corpus reads (by extension).
pub fn is_mesh_name(name: &str) -> bool {
    let n = name.to_ascii_lowercase();
    let n = n.strip_suffix(".gz").unwrap_or(&n);
    n.ends_with(".ply") || n.ends_with(".obj") || n.ends_with(".off")
}

/// For tests: the real meshes, or None after printing why they are skipped. Panics under `CI=true`.
pub fn meshes_or_skip(test: &str) -> Option<Vec<PathBuf>> {
    match meshes_dir() {
        Ok(d) => Some(mesh_files(&d)),
        Err(why) => {
            if std::env::var("CI").as_deref() == Ok("true") {
                panic!("{test}: {why}; CI=true requires the real mesh set");
            }
            eprintln!("{test}: skipped: {why}");
            None
        }
    }
}

/// A named mesh from the set, e.g. "paper/bun_zipper.ply.gz".
pub fn mesh_path(rel: &str) -> Result<PathBuf, String> {
    let p = meshes_dir()?.join(rel);
    if p.is_file() {
        Ok(p)
    } else {
        Err(format!("{} not found", p.display()))
    }
}

/// The glTF test files' directory (`$CDE_GLTF`, else `gltf` beside the mesh directory, by default
/// `../shared/gltf`), or why there is none.
pub fn gltf_dir() -> Result<PathBuf, String> {
    let dir = match (std::env::var_os("CDE_GLTF"), std::env::var_os("CDE_MESHES")) {
        (Some(d), _) => PathBuf::from(d),
        (None, Some(m)) => PathBuf::from(m).join("../gltf"),
        (None, None) => Path::new(env!("CARGO_MANIFEST_DIR")).join("../../shared/gltf"),
    };
    if dir.is_dir() {
        Ok(dir)
    } else {
        Err(format!("glTF test files not found at {} (set CDE_GLTF)", dir.display()))
    }
}

/// For tests: the glTF directory, or None after printing why it is skipped. Panics under `CI=true`.
pub fn gltf_dir_or_skip(test: &str) -> Option<PathBuf> {
    match gltf_dir() {
        Ok(d) => Some(d),
        Err(why) => {
            if std::env::var("CI").as_deref() == Ok("true") {
                panic!("{test}: {why}; CI=true requires the glTF test files");
            }
            eprintln!("{test}: skipped: {why}");
            None
        }
    }
}
