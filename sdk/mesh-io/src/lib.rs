//! `signbot-mesh-io`: the mesh files of robot descriptions.
//!
//! - [`MeshLocator`] (from `signbot_core::model::mesh_path`) turns a URDF `<mesh filename>` into a file: `package://NAME/…` searched in
//!   a list of folders as ROS does (`--package-path`, `ROS_PACKAGE_PATH`), `file://` and plain
//!   paths (relative to the URDF's folder).
//! - [`read_mesh`] reads STL (binary or ASCII) and Wavefront OBJ into one [`TriMesh`] (metres,
//!   the file's own axes; the URDF's `scale` is applied by the caller), bounded as every input of
//!   signbot is ([`signbot_core::limits`]). COLLADA (`.dae`) is refused by name: no well-kept
//!   reader exists in Rust, and convert-to-STL is one command in any mesh tool.
//!
//! # Example
//!
//! ```
//! use signbot_mesh_io::{read_mesh, MeshLocator};
//!
//! let dir = std::env::temp_dir().join(format!("signbot-mesh-doc-{}", std::process::id()));
//! std::fs::create_dir_all(dir.join("my_robot/meshes")).unwrap();
//! std::fs::write(
//!     dir.join("my_robot/meshes/tri.obj"),
//!     "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
//! )
//! .unwrap();
//! let locator = MeshLocator::new(None, vec![dir.clone()]);
//! let path = locator.locate("package://my_robot/meshes/tri.obj")?;
//! let mesh = read_mesh(&path)?;
//! assert_eq!((mesh.vertices.len(), mesh.triangles.len()), (3, 1));
//! # std::fs::remove_dir_all(&dir).unwrap();
//! # Ok::<(), signbot_mesh_io::MeshError>(())
//! ```

#![warn(missing_docs)]

mod read;

pub use read::{read_mesh, read_mesh_bytes, MeshFormat};
pub use signbot_core::model::mesh_path::{MeshLocator, MeshPathError, PACKAGE_PATH_ENV};

use std::path::PathBuf;

/// Bound on the triangles of one mesh: 4 million (a detailed scanned part has a few hundred
/// thousand; a robot's collision meshes a few thousand).
pub const MAX_MESH_TRIANGLES: usize = 4_000_000;

/// A triangle mesh: vertices and counter-clockwise triangles indexing them.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TriMesh {
    /// Vertex positions, in the file's units and axes.
    pub vertices: Vec<[f32; 3]>,
    /// Triangles, as indices into `vertices`.
    pub triangles: Vec<[u32; 3]>,
}

impl TriMesh {
    /// The axis-aligned bounds `(min, max)`, or `None` for no vertex.
    pub fn bounds(&self) -> Option<([f32; 3], [f32; 3])> {
        let first = *self.vertices.first()?;
        Some(self.vertices.iter().fold((first, first), |(lo, hi), v| {
            (
                [lo[0].min(v[0]), lo[1].min(v[1]), lo[2].min(v[2])],
                [hi[0].max(v[0]), hi[1].max(v[1]), hi[2].max(v[2])],
            )
        }))
    }
}

/// Why a mesh could not be found or read.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MeshError {
    /// The filename names no file here.
    #[error(transparent)]
    Path(#[from] MeshPathError),
    /// A file format not read here.
    #[error("{}: {detail}", path.display())]
    Unsupported {
        /// The file.
        path: PathBuf,
        /// What is not supported, and what to do.
        detail: String,
    },
    /// The file is not a valid mesh of its format, or over a limit.
    #[error("{}: {detail}", path.display())]
    Malformed {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        detail: String,
    },
    /// The file could not be read (not a regular file, over the byte limit, I/O).
    #[error(transparent)]
    Input(#[from] signbot_core::limits::InputError),
}
