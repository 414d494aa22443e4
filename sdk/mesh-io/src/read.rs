//! STL and OBJ files into a [`TriMesh`].

use std::io::Cursor;
use std::path::Path;

use signbot_core::limits;

use crate::{MeshError, TriMesh, MAX_MESH_TRIANGLES};

/// A mesh file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
#[non_exhaustive]
pub enum MeshFormat {
    /// STL, binary or ASCII.
    Stl,
    /// Wavefront OBJ (positions and faces; polygons triangulated; materials ignored).
    Obj,
}

impl MeshFormat {
    /// The format a file's extension names (case-insensitive), or why it is not read.
    fn of(path: &Path) -> Result<Self, MeshError> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .unwrap_or_default();
        match ext.as_str() {
            "stl" => Ok(Self::Stl),
            "obj" => Ok(Self::Obj),
            "dae" => Err(MeshError::Unsupported {
                path: path.to_owned(),
                detail: "COLLADA (.dae) meshes are not read; convert it to STL or OBJ (e.g. \
                         `meshlabserver -i part.dae -o part.stl`, or Blender) and point the URDF \
                         at that"
                    .into(),
            }),
            other => Err(MeshError::Unsupported {
                path: path.to_owned(),
                detail: format!(
                    "mesh format '.{other}' is not read (STL and OBJ are, by extension)"
                ),
            }),
        }
    }
}

/// Reads an STL or OBJ file (by its extension), at most
/// [`limits::max_input_bytes`] bytes and [`MAX_MESH_TRIANGLES`] triangles.
pub fn read_mesh(path: &Path) -> Result<TriMesh, MeshError> {
    let format = MeshFormat::of(path)?;
    let bytes = limits::read_bounded(path, limits::max_input_bytes())?;
    read_mesh_bytes(&bytes, format, path)
}

/// Reads mesh bytes of `format`; `path` names them in errors.
pub fn read_mesh_bytes(
    bytes: &[u8],
    format: MeshFormat,
    path: &Path,
) -> Result<TriMesh, MeshError> {
    let malformed = |detail: String| MeshError::Malformed {
        path: path.to_owned(),
        detail,
    };
    let mesh = match format {
        MeshFormat::Stl => read_stl(bytes).map_err(malformed)?,
        MeshFormat::Obj => read_obj(bytes).map_err(malformed)?,
    };
    check(&mesh).map_err(malformed)?;
    Ok(mesh)
}

fn read_stl(bytes: &[u8]) -> Result<TriMesh, String> {
    let ascii = bytes.trim_ascii_start().starts_with(b"solid")
        // Some binary STL headers start with "solid" too; a binary file's size says so.
        && !is_binary_stl(bytes);
    if !ascii {
        // 80-byte header, a u32 count, 50 bytes per triangle: the count must match the size,
        // or the reader would go on past a truncated file's end.
        if bytes.len() < 84 {
            return Err(format!(
                "{} bytes: not an STL file (a binary STL has at least 84)",
                bytes.len()
            ));
        }
        let count = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
        let expected = 84 + 50 * count;
        if expected != bytes.len() as u64 {
            return Err(format!(
                "binary STL header says {count} triangles ({expected} bytes), the file has {} \
                 bytes (truncated or not an STL file)",
                bytes.len()
            ));
        }
        if count as usize > MAX_MESH_TRIANGLES {
            return Err(too_many(count as usize));
        }
    }
    let mut cursor = Cursor::new(bytes);
    let indexed =
        stl_io::read_stl(&mut cursor).map_err(|e| format!("not a valid STL file: {e}"))?;
    let vertices = indexed.vertices.iter().map(|v| v.0).collect();
    let triangles = indexed
        .faces
        .iter()
        .map(|f| {
            let [a, b, c] = f.vertices;
            // At most 3 vertices per triangle, and triangles are bounded: indices fit u32.
            [a as u32, b as u32, c as u32]
        })
        .collect();
    Ok(TriMesh {
        vertices,
        triangles,
    })
}

fn is_binary_stl(bytes: &[u8]) -> bool {
    bytes.len() >= 84 && {
        let count = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as u64;
        84 + 50 * count == bytes.len() as u64
    }
}

fn read_obj(bytes: &[u8]) -> Result<TriMesh, String> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: false,
        ignore_points: true,
        ignore_lines: true,
    };
    let mut reader = Cursor::new(bytes);
    // Materials (.mtl) are colours and textures, not geometry: never opened.
    let (models, _materials) = tobj::load_obj_buf(&mut reader, &options, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .map_err(|e| format!("not a valid OBJ file: {e}"))?;
    let mut mesh = TriMesh::default();
    for model in &models {
        let m = &model.mesh;
        let base = mesh.vertices.len();
        if m.positions.len() % 3 != 0 || m.indices.len() % 3 != 0 {
            return Err("positions or faces not in threes after triangulation".into());
        }
        mesh.vertices
            .extend(m.positions.chunks_exact(3).map(|p| [p[0], p[1], p[2]]));
        let n = m.positions.len() / 3;
        for t in m.indices.chunks_exact(3) {
            if t.iter().any(|&i| i as usize >= n) {
                return Err(format!(
                    "a face indexes vertex {} of {n}",
                    t.iter().max().unwrap_or(&0)
                ));
            }
            if mesh.triangles.len() >= MAX_MESH_TRIANGLES {
                return Err(too_many(mesh.triangles.len() + 1));
            }
            let at = |i: u32| u32::try_from(base + i as usize).map_err(|_| too_many(usize::MAX));
            mesh.triangles.push([at(t[0])?, at(t[1])?, at(t[2])?]);
        }
    }
    Ok(mesh)
}

fn too_many(count: usize) -> String {
    format!("more than {MAX_MESH_TRIANGLES} triangles ({count}); simplify the mesh")
}

/// A mesh with at least one triangle and finite vertices.
fn check(mesh: &TriMesh) -> Result<(), String> {
    if mesh.triangles.is_empty() {
        return Err("no triangles".into());
    }
    if mesh.triangles.len() > MAX_MESH_TRIANGLES {
        return Err(too_many(mesh.triangles.len()));
    }
    if let Some(i) = mesh
        .vertices
        .iter()
        .position(|v| v.iter().any(|x| !x.is_finite()))
    {
        return Err(format!("vertex {i} is not finite: {:?}", mesh.vertices[i]));
    }
    Ok(())
}
