//! Collision meshes as convex hulls (issue 20): a robot whose feet are meshes stands on them.
//!
//! rapier collides convex shapes fast and robustly; a triangle mesh as such has no inside (a
//! foot would sink into the ground plane between its triangles). Each mesh becomes the convex
//! hull of its vertices (parry's quickhull), as MuJoCo does with every collision mesh.

use std::collections::HashMap;
use std::path::PathBuf;

use nalgebra::Vector3;
use signbot_core::model::mesh_path::MeshLocator;

use crate::convert::real;
use crate::rapier::geometry::SharedShape;
use crate::rapier::math::Vector;

/// The convex hulls of a world's collision meshes, each file read once (a robot's left and
/// right feet often share one).
#[derive(Default)]
pub(crate) struct HullCache {
    files: HashMap<PathBuf, Vec<[f32; 3]>>,
}

impl HullCache {
    /// The convex hull of the mesh `filename` (as the URDF writes it) scaled by `scale`, or a
    /// message naming the file and what is wrong.
    pub(crate) fn hull(
        &mut self,
        locator: &MeshLocator,
        filename: &str,
        scale: &Vector3<f64>,
    ) -> Result<SharedShape, String> {
        let path = locator.locate(filename).map_err(|e| e.to_string())?;
        if !self.files.contains_key(&path) {
            let mesh = signbot_mesh_io::read_mesh(&path).map_err(|e| e.to_string())?;
            self.files.insert(path.clone(), mesh.vertices);
        }
        let points: Vec<Vector> = self.files[&path]
            .iter()
            .map(|v| {
                Vector::new(
                    real(f64::from(v[0]) * scale.x),
                    real(f64::from(v[1]) * scale.y),
                    real(f64::from(v[2]) * scale.z),
                )
            })
            .collect();
        SharedShape::convex_hull(&points).ok_or_else(|| {
            format!(
                "mesh '{filename}' ({}): its vertices span no volume (flat or degenerate), so it \
                 has no convex hull to collide with",
                path.display()
            )
        })
    }
}
