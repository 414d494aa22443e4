//! The mesh shapes of a robot's URDF, read and embedded in the page (STL and OBJ, through
//! `signbot::mesh`), each file once.
//!
//! A visual mesh that cannot be drawn (not found, unreadable, over the page's budget) is left
//! out and named in the page's note: the rest of the robot still shows, as in RViz.

use std::collections::HashMap;
use std::path::PathBuf;

use serde_json::{json, Value};
use signbot::embodiment::EmbodimentSpec;
use signbot::mesh::{read_mesh, MeshLocator};

use super::base64;

/// Bound on the triangles one page embeds (about 12 bytes each as base64 vertices and
/// indices): keeps a page of a mesh-heavy robot within tens of megabytes.
pub(super) const PAGE_TRIANGLE_BUDGET: usize = 1_500_000;

/// The meshes a page embeds, by file.
#[derive(Debug)]
pub(super) struct MeshTable {
    locator: MeshLocator,
    index: HashMap<PathBuf, usize>,
    meshes: Vec<Value>,
    triangles: usize,
    /// Meshes left out, one line each.
    pub(super) left_out: Vec<String>,
}

impl MeshTable {
    pub(super) fn new(spec: &EmbodimentSpec) -> Self {
        Self {
            locator: MeshLocator::with_env(
                spec.urdf_path().parent().map(Into::into),
                spec.package_paths().to_vec(),
            ),
            index: HashMap::new(),
            meshes: Vec::new(),
            triangles: 0,
            left_out: Vec::new(),
        }
    }

    /// The table index of the mesh `filename`, reading it the first time; `None` (and a line
    /// in `left_out`) when it cannot be drawn.
    pub(super) fn add(&mut self, link: &str, filename: &str) -> Option<usize> {
        let path = match self.locator.locate(filename) {
            Ok(p) => p,
            Err(e) => {
                self.left_out.push(format!("link '{link}': {e}"));
                return None;
            }
        };
        if let Some(&i) = self.index.get(&path) {
            return Some(i);
        }
        let mesh = match read_mesh(&path) {
            Ok(m) => m,
            Err(e) => {
                self.left_out.push(format!("link '{link}': {e}"));
                return None;
            }
        };
        if self.triangles + mesh.triangles.len() > PAGE_TRIANGLE_BUDGET {
            self.left_out.push(format!(
                "link '{link}': mesh '{filename}' ({} triangles) is over the page's budget of \
                 {PAGE_TRIANGLE_BUDGET} triangles",
                mesh.triangles.len()
            ));
            return None;
        }
        self.triangles += mesh.triangles.len();
        let positions: Vec<u8> = mesh
            .vertices
            .iter()
            .flatten()
            .flat_map(|x| x.to_le_bytes())
            .collect();
        let indices: Vec<u8> = mesh
            .triangles
            .iter()
            .flatten()
            .flat_map(|i| i.to_le_bytes())
            .collect();
        self.meshes.push(json!({
            "positions_f32": base64(&positions),
            "indices_u32": base64(&indices),
        }));
        self.index.insert(path, self.meshes.len() - 1);
        Some(self.meshes.len() - 1)
    }

    /// The embedded meshes, in index order.
    pub(super) fn into_json(self) -> (Vec<Value>, Vec<String>) {
        (self.meshes, self.left_out)
    }
}
