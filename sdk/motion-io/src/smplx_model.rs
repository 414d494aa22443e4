//! SMPL-X model files (`SMPLX_NEUTRAL.npz`, `SMPLX_MALE_2020.npz`, … as users download them
//! from smpl-x.is.tue.mpg.de): the arrays that give a body shape's joints and the mean hand.
//!
//! Read: `v_template` (V, 3), `shapedirs` (V, 3, B), `J_regressor` (55, V), `hands_meanl` and
//! `hands_meanr` (45,), `kintree_table` (2, 55), each float32 or float64 (`kintree_table` any
//! integer dtype), either byte order, C or Fortran order. Everything else in the file
//! (`posedirs`, `f`, `weights`, pickled object arrays such as `part2num`, …) is never inflated.
//!
//! The joints are linear in the shape, `J(β) = J_regressor · v_template + (J_regressor ·
//! shapedirs) · β`, so the reader keeps only the regressed template joints (55 × 3) and joint
//! shape directions (55 × 3 × B); the mesh-sized arrays are dropped once read.
//!
//! Memory: each member is inflated to the size its zip directory declares (at most), then copied
//! once into its array and once into f64 values, so reading takes about three times the largest
//! member (`shapedirs`: 100 MB of float64 for the 400 components of the 2020 files) plus the file
//! itself; files over [`MAX_MODEL_FILE_BYTES`] are refused before they are read.

use std::path::{Path, PathBuf};

use signbot_core::motion::skeleton::{HumanSkeleton, SkeletonError, HAND_POSE_VALUES};
use signbot_core::motion::smplx::{JOINT_COUNT, PARENTS};

use super::array::RawArray;
use super::zip::ZipArchive;
use super::{npy, read_bytes, MotionError};

/// The largest model file [`read_smplx_model`] reads (1 GiB). Real SMPL-X files are 100–170 MB
/// decompressed (their `.npz` is stored, so about that on disk too).
pub const MAX_MODEL_FILE_BYTES: u64 = 1 << 30;

/// The most vertices a model may have (SMPL-X has 10 475).
const MAX_VERTICES: usize = 1 << 20;

/// The most shape components (SMPL-X 2020 files: 400).
const MAX_COMPONENTS: usize = 4096;

/// The joint-level content of an SMPL-X model file: what [`SmplxModel::skeleton`] needs to give
/// any body shape's skeleton with the model's mean hand.
#[derive(Debug, Clone, PartialEq)]
pub struct SmplxModel {
    file: PathBuf,
    vertices: usize,
    components: usize,
    /// `J_regressor · v_template`, 55 × 3, row-major.
    joints: Vec<f64>,
    /// `J_regressor · shapedirs`, 55 × 3 × B, row-major.
    joint_shapedirs: Vec<f64>,
    hands_mean: [Vec<f64>; 2],
}

/// Reads an SMPL-X model `.npz` (`SMPLX_NEUTRAL.npz`, `SMPLX_MALE_2020.npz`, …): `v_template`,
/// `shapedirs`, `J_regressor`, `hands_meanl`, `hands_meanr` and `kintree_table`, float32 or
/// float64, either byte order, C or Fortran order; nothing else in the file is inflated. The
/// joints are linear in the shape, so only the regressed joints and joint shape directions are
/// kept.
pub fn read_smplx_model(path: impl AsRef<Path>) -> Result<SmplxModel, MotionError> {
    let path = path.as_ref();
    let size = std::fs::metadata(path)
        .map_err(|e| MotionError::io(path, e))?
        .len();
    if size > MAX_MODEL_FILE_BYTES {
        return Err(MotionError::unsupported(
            path,
            "SMPL-X model file",
            format!("{size} bytes; at most {MAX_MODEL_FILE_BYTES} are read"),
        ));
    }
    smplx_model_from_bytes(&read_bytes(path)?, path)
}

/// Parses an SMPL-X model `.npz` held in memory (`file` names it in errors).
pub fn smplx_model_from_bytes(bytes: &[u8], file: &Path) -> Result<SmplxModel, MotionError> {
    let zip = ZipArchive::open(bytes, file)?;
    let array = |key: &str| -> Result<RawArray, MotionError> {
        let member = zip
            .read(&format!("{key}.npy"))?
            .ok_or_else(|| MotionError::missing(file, key))?;
        npy::parse(&member, file, key)
    };
    let floats = |key: &str, a: &RawArray| -> Result<Vec<f64>, MotionError> {
        if !a.dtype.is_float() {
            return Err(MotionError::dtype(
                file,
                key,
                "float32 or float64",
                a.dtype.name(),
            ));
        }
        let v = a.to_f64().unwrap_or_default();
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(MotionError::NonFinite {
                file: file.to_path_buf(),
                key: key.into(),
                frame: 0,
                index: i,
                value: v[i],
            });
        }
        Ok(v)
    };

    let template = array("v_template")?;
    let vertices = match template.shape[..] {
        [v, 3] if v > 0 && v <= MAX_VERTICES => v,
        _ => {
            return Err(MotionError::shape(
                file,
                "v_template",
                format!("(V, 3) with 0 < V <= {MAX_VERTICES} (SMPL-X: (10475, 3))"),
                &template.shape,
            ))
        }
    };
    let v_template = floats("v_template", &template)?;
    drop(template);

    let regressor = array("J_regressor")?;
    if regressor.shape != [JOINT_COUNT, vertices] {
        return Err(MotionError::shape(
            file,
            "J_regressor",
            format!("({JOINT_COUNT}, {vertices}) (55 joints × the vertices of v_template)"),
            &regressor.shape,
        ));
    }
    let j_regressor = floats("J_regressor", &regressor)?;
    drop(regressor);

    let dirs = array("shapedirs")?;
    let components = match dirs.shape[..] {
        [v, 3, b] if v == vertices && b <= MAX_COMPONENTS => b,
        _ => {
            return Err(MotionError::shape(
                file,
                "shapedirs",
                format!("({vertices}, 3, B) with B <= {MAX_COMPONENTS}"),
                &dirs.shape,
            ))
        }
    };
    let shapedirs = floats("shapedirs", &dirs)?;
    drop(dirs);

    let mut hands_mean: [Vec<f64>; 2] = Default::default();
    for (slot, key) in hands_mean.iter_mut().zip(["hands_meanl", "hands_meanr"]) {
        let a = array(key)?;
        if a.shape != [HAND_POSE_VALUES] {
            return Err(MotionError::shape(
                file,
                key,
                format!("({HAND_POSE_VALUES},) (15 hand joints × axis-angle)"),
                &a.shape,
            ));
        }
        *slot = floats(key, &a)?;
    }

    check_kintree(file, &array("kintree_table")?)?;

    // Regress the template and the shape directions onto the joints (J_regressor is sparse in
    // real files: skip its zeros).
    let mut joints = vec![0.0; JOINT_COUNT * 3];
    let mut joint_shapedirs = vec![0.0; JOINT_COUNT * 3 * components];
    for j in 0..JOINT_COUNT {
        for (i, &w) in j_regressor[j * vertices..(j + 1) * vertices]
            .iter()
            .enumerate()
        {
            if w == 0.0 {
                continue;
            }
            for k in 0..3 {
                joints[3 * j + k] += w * v_template[3 * i + k];
                let src = &shapedirs[(3 * i + k) * components..(3 * i + k + 1) * components];
                let dst = &mut joint_shapedirs[(3 * j + k) * components..][..components];
                for (d, s) in dst.iter_mut().zip(src) {
                    *d += w * s;
                }
            }
        }
    }
    Ok(SmplxModel {
        file: file.to_path_buf(),
        vertices,
        components,
        joints,
        joint_shapedirs,
        hands_mean,
    })
}

/// `kintree_table` (2, 55): row 0 the parents (the root's any value outside 0..55, e.g. -1 or
/// 4294967295), row 1 the joint ids 0..55; the tree must be SMPL-X's.
fn check_kintree(file: &Path, a: &RawArray) -> Result<(), MotionError> {
    let key = "kintree_table";
    if !matches!(a.dtype.kind, b'i' | b'u') || !a.dtype.is_numeric() {
        return Err(MotionError::dtype(
            file,
            key,
            "an integer dtype",
            a.dtype.name(),
        ));
    }
    if a.shape != [2, JOINT_COUNT] {
        return Err(MotionError::shape(file, key, "(2, 55)", &a.shape));
    }
    let v = a.to_f64().unwrap_or_default();
    for j in 0..JOINT_COUNT {
        let (parent, id) = (v[j], v[JOINT_COUNT + j]);
        let ok_parent = match PARENTS[j] {
            Some(p) => parent == p as f64,
            None => !(0.0..JOINT_COUNT as f64).contains(&parent),
        };
        if id != j as f64 || !ok_parent {
            return Err(MotionError::malformed(
                file,
                format!("`{key}`"),
                format!(
                    "joint {j} is listed as {id} with parent {parent}; expected the SMPL-X tree \
                     (joint {j}, parent {}): not an SMPL-X model (SMPL and SMPL+H have other \
                     joints)",
                    PARENTS[j].map_or("none".to_string(), |p| p.to_string())
                ),
            ));
        }
    }
    Ok(())
}

impl SmplxModel {
    /// The file the model was read from.
    pub fn file(&self) -> &Path {
        &self.file
    }

    /// Vertices of the model's mesh (SMPL-X: 10 475).
    pub fn vertices(&self) -> usize {
        self.vertices
    }

    /// Shape components in `shapedirs` (B): the most betas [`Self::skeleton`] takes.
    pub fn shape_components(&self) -> usize {
        self.components
    }

    /// The mean hand poses `[hands_meanl, hands_meanr]` (45 values each).
    pub fn hands_mean(&self) -> [&[f64]; 2] {
        [&self.hands_mean[0], &self.hands_mean[1]]
    }

    /// The rest joints of body shape `betas` (the first `betas.len()` components; none gives
    /// the template), `J_regressor · (v_template + shapedirs · β)`, 55 × `[x, y, z]`, SMPL-X
    /// frame.
    pub fn joints(&self, betas: &[f64]) -> Result<Vec<[f64; 3]>, SkeletonError> {
        let skeleton = self.shaped(betas)?;
        Ok(skeleton
            .rest_positions()
            .iter()
            .map(|p| [p.x, p.y, p.z])
            .collect())
    }

    /// The skeleton of body shape `betas` with the model's mean hand
    /// ([`HumanSkeleton::from_smplx_model`], [`HumanSkeleton::with_hands_mean`]), so that
    /// mean-relative hand poses (`flat_hand_mean = false`) are evaluated correctly.
    pub fn skeleton(&self, betas: &[f64]) -> Result<HumanSkeleton, SkeletonError> {
        self.shaped(betas)?
            .with_hands_mean(&self.hands_mean[0], &self.hands_mean[1])
    }

    /// The regressed joints as a 55-vertex "mesh" with the identity regressor: the same
    /// `J(β)` as the full mesh, by linearity.
    fn shaped(&self, betas: &[f64]) -> Result<HumanSkeleton, SkeletonError> {
        let mut identity = vec![0.0; JOINT_COUNT * JOINT_COUNT];
        for j in 0..JOINT_COUNT {
            identity[j * JOINT_COUNT + j] = 1.0;
        }
        HumanSkeleton::from_smplx_model(&self.joints, &self.joint_shapedirs, &identity, betas)
    }
}
