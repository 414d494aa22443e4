//! Motion I/O and retargeting: human clips and robot references as numpy arrays.

use std::path::PathBuf;

use numpy::{PyArray1, PyArray2, PyArray3, PyArrayDyn};
use pyo3::prelude::*;
use rayon::prelude::*;

use signbot::embodiment::EmbodimentSpec;
use signbot::motion::io::SmplxModel;
use signbot::motion::io::{self as mio, NativeFormat};
use signbot::motion::skeleton::HumanSkeleton;
use signbot::motion::{HumanMotion, RobotReference, SmplxClip, POSE_VALUES};
use signbot::retarget::body::BodyRetargetOptions;
use signbot::retarget::retarget_clip_full;

use crate::embodiment::{flat, frames2, frames3, PyEmbodiment};
use crate::errors;

/// Human motion read from a file or made from arrays: an SMPL-X clip (`kind == "smplx"`) or a
/// real signer's keypoints (`kind == "keypoints"`).
#[pyclass(name = "Motion", module = "signbot._native", frozen)]
#[derive(Debug, Clone)]
pub(crate) struct PyMotion {
    pub(crate) motion: HumanMotion,
}

#[pymethods]
impl PyMotion {
    /// An SMPL-X clip from arrays: `poses` (frames, 165) axis-angle [rad] in SMPL-X joint
    /// order, `trans` (frames, 3) [m], `fps` [Hz], `betas`, and whether the hand poses are
    /// absolute (`flat_hand_mean=True`) or offsets from the mean hand.
    #[staticmethod]
    #[pyo3(signature = (poses, trans, fps, betas=None, flat_hand_mean=true, text=None))]
    fn smplx(
        poses: &Bound<'_, PyArrayDyn<f64>>,
        trans: &Bound<'_, PyArrayDyn<f64>>,
        fps: f64,
        betas: Option<Vec<f64>>,
        flat_hand_mean: bool,
        text: Option<String>,
    ) -> PyResult<Self> {
        let poses = flat("poses", poses, POSE_VALUES)?;
        let trans = flat("trans", trans, 3)?;
        let clip = SmplxClip {
            fps,
            poses,
            trans,
            betas: betas.unwrap_or_else(|| vec![0.0; 10]),
            flat_hand_mean,
            text,
        };
        clip.validate().map_err(errors::motion)?;
        Ok(Self {
            motion: HumanMotion::Smplx(clip),
        })
    }

    /// "smplx" or "keypoints".
    #[getter]
    fn kind(&self) -> &'static str {
        match &self.motion {
            HumanMotion::Smplx(_) => "smplx",
            HumanMotion::Keypoints(_) => "keypoints",
        }
    }

    #[getter]
    fn fps(&self) -> f64 {
        match &self.motion {
            HumanMotion::Smplx(c) => c.fps,
            HumanMotion::Keypoints(k) => k.fps,
        }
    }

    #[getter]
    fn frames(&self) -> usize {
        match &self.motion {
            HumanMotion::Smplx(c) => c.frames(),
            HumanMotion::Keypoints(k) => k.frames(),
        }
    }

    #[getter]
    fn text(&self) -> Option<String> {
        match &self.motion {
            HumanMotion::Smplx(c) => c.text.clone(),
            HumanMotion::Keypoints(k) => k.text.clone(),
        }
    }

    /// Whether a clip's hand poses are absolute (`True`) or relative to the SMPL-X mean hand
    /// (`False`: retargeting its hands needs `smplx_model=`); `None` for keypoints.
    #[getter]
    fn flat_hand_mean(&self) -> Option<bool> {
        match &self.motion {
            HumanMotion::Smplx(c) => Some(c.flat_hand_mean),
            HumanMotion::Keypoints(_) => None,
        }
    }

    /// The arrays: for a clip `poses` (F, 165), `trans` (F, 3), `betas`; for keypoints `body`
    /// (F, 9, 3), `left_hand` / `right_hand` (F, 21, 3) [m] and `left_present` /
    /// `right_present` (F,).
    fn arrays<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
        let d = pyo3::types::PyDict::new(py);
        match &self.motion {
            HumanMotion::Smplx(c) => {
                d.set_item("poses", frames2(py, &c.poses, POSE_VALUES)?)?;
                d.set_item("trans", frames2(py, &c.trans, 3)?)?;
                d.set_item("betas", PyArray1::from_slice(py, &c.betas))?;
                d.set_item("flat_hand_mean", c.flat_hand_mean)?;
            }
            HumanMotion::Keypoints(k) => {
                let body = k.body.len() / (k.frames().max(1) * 3);
                d.set_item("body", frames3(py, &k.body, body.max(1))?)?;
                for (i, side) in ["left", "right"].iter().enumerate() {
                    d.set_item(format!("{side}_hand"), frames3(py, &k.hands[i], 21)?)?;
                    d.set_item(
                        format!("{side}_present"),
                        PyArray1::from_slice(py, &k.hand_present[i]),
                    )?;
                }
            }
        }
        Ok(d)
    }

    /// Writes an SMPL-X clip as a signbot motion file (`format` "binary" or "json"),
    /// atomically.
    #[pyo3(signature = (path, format="binary"))]
    fn write(&self, py: Python<'_>, path: PathBuf, format: &str) -> PyResult<()> {
        let format = native_format(format)?;
        match &self.motion {
            HumanMotion::Smplx(c) => py
                .detach(|| mio::write_clip(&path, c, format))
                .map_err(errors::motion),
            HumanMotion::Keypoints(_) => Err(errors::motion(
                "keypoint clips have no signbot file format: keep the .pose file",
            )),
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "Motion(kind='{}', frames={}, fps={})",
            self.kind(),
            self.frames(),
            self.fps()
        )
    }
}

/// A robot reference (the retargeter's output, the episode's goal): per frame the joint
/// positions and velocities in the model's canonical order, the keypoints, the root pose and
/// velocity.
#[pyclass(name = "Reference", module = "signbot._native", frozen)]
#[derive(Debug, Clone)]
pub(crate) struct PyReference {
    pub(crate) reference: RobotReference,
}

#[pymethods]
impl PyReference {
    /// A copy (the reference is immutable: the same data).
    fn __copy__(&self) -> Self {
        self.clone()
    }

    /// A deep copy, as `gymnasium.make` takes of an environment's keyword arguments (its env
    /// checker re-makes the environment from them).
    fn __deepcopy__(&self, _memo: &Bound<'_, PyAny>) -> Self {
        self.clone()
    }

    /// Pickling (Ray, multiprocessing): the reference in signbot's binary format, exact.
    fn __reduce__<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<(Bound<'py, PyAny>, (Bound<'py, pyo3::types::PyBytes>,))> {
        let bytes = mio::reference_to_binary(&self.reference).map_err(errors::motion)?;
        let rebuild = py
            .import("signbot._native")?
            .getattr("_reference_from_bytes")?;
        Ok((rebuild, (pyo3::types::PyBytes::new(py, &bytes),)))
    }

    #[getter]
    fn embodiment(&self) -> &str {
        &self.reference.embodiment
    }
    #[getter]
    fn fps(&self) -> f64 {
        self.reference.fps
    }
    #[getter]
    fn frames(&self) -> usize {
        self.reference.frames()
    }
    #[getter]
    fn duration(&self) -> f64 {
        self.reference.frames().saturating_sub(1) as f64 / self.reference.fps
    }
    #[getter]
    fn dof_names(&self) -> Vec<String> {
        self.reference.dof_names.clone()
    }
    #[getter]
    fn keypoint_names(&self) -> Vec<String> {
        self.reference.keypoint_names.clone()
    }
    #[getter]
    fn text(&self) -> Option<String> {
        self.reference.text.clone()
    }
    /// Joint positions (F, dof) [rad or m].
    #[getter]
    fn q<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        frames2(py, &self.reference.q, self.reference.dof().max(1))
    }
    /// Joint velocities (F, dof) [rad/s or m/s].
    #[getter]
    fn qd<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        frames2(py, &self.reference.qd, self.reference.dof().max(1))
    }
    /// Keypoints (F, K, 3) [m].
    #[getter]
    fn keypoints<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        frames3(
            py,
            &self.reference.keypoints,
            self.reference.keypoint_names.len().max(1),
        )
    }
    /// Root position (F, 3) [m].
    #[getter]
    fn root_position<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        frames2(py, &self.reference.root_position, 3)
    }
    /// Root orientation quaternions (F, 4), xyzw.
    #[getter]
    fn root_orientation_xyzw<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        frames2(py, &self.reference.root_orientation_xyzw, 4)
    }

    /// Writes the reference (`format` "binary" or "json") atomically: a reader never sees a
    /// half-written file.
    #[pyo3(signature = (path, format="binary"))]
    fn write(&self, py: Python<'_>, path: PathBuf, format: &str) -> PyResult<()> {
        let format = native_format(format)?;
        py.detach(|| mio::write_reference(&path, &self.reference, format))
            .map_err(errors::motion)
    }

    fn __repr__(&self) -> String {
        format!(
            "Reference(embodiment='{}', frames={}, fps={})",
            self.reference.embodiment,
            self.reference.frames(),
            self.reference.fps
        )
    }
}

fn native_format(format: &str) -> PyResult<NativeFormat> {
    match format {
        "binary" => Ok(NativeFormat::Binary),
        "json" => Ok(NativeFormat::Json),
        other => Err(errors::argument(format!(
            "format '{other}': expected 'binary' or 'json'"
        ))),
    }
}

/// Reads any human motion file the CLI reads (AMASS .npz, SignAvatars / SOKE pickles, .pose,
/// signbot's clip files).
#[pyfunction]
pub(crate) fn read_motion(py: Python<'_>, path: PathBuf) -> PyResult<PyMotion> {
    let motion = py
        .detach(|| mio::read_motion(&path))
        .map_err(errors::motion)?;
    Ok(PyMotion { motion })
}

/// A reference from signbot's binary format (how a pickled [`PyReference`] comes back).
#[pyfunction]
pub(crate) fn _reference_from_bytes(bytes: &[u8]) -> PyResult<PyReference> {
    let reference = mio::reference_from_bytes(bytes, std::path::Path::new("<pickled reference>"))
        .map_err(errors::motion)?;
    Ok(PyReference { reference })
}

/// Reads a robot reference file (JSON or binary).
#[pyfunction]
pub(crate) fn read_reference(py: Python<'_>, path: PathBuf) -> PyResult<PyReference> {
    let reference = py
        .detach(|| mio::read_reference(&path))
        .map_err(errors::motion)?;
    Ok(PyReference { reference })
}

/// How to retarget: the SMPL-X body model (its shape and mean hands), and whether the hands are
/// retargeted too.
#[derive(Debug)]
struct How {
    model: Option<SmplxModel>,
    hands: bool,
}

impl How {
    /// `smplx_model` read once (a bad file is an error naming it).
    fn new(smplx_model: Option<PathBuf>, hands: bool) -> PyResult<Self> {
        let model = smplx_model
            .map(|p| mio::read_smplx_model(&p))
            .transpose()
            .map_err(errors::motion)?;
        Ok(Self { model, hands })
    }

    /// Human motion retargeted as `signbot retarget` does: an SMPL-X clip on the model's
    /// skeleton shaped by the clip's betas (else the built-in one), its hands by their
    /// retargeters unless `hands` is false; a keypoint clip by
    /// [`signbot::retarget::retarget_motion`]. A clip whose hand poses are relative to the mean
    /// hand is refused without a model that carries it, rather than retargeted without hands.
    fn retarget(
        &self,
        spec: &EmbodimentSpec,
        motion: &HumanMotion,
    ) -> Result<RobotReference, String> {
        let HumanMotion::Smplx(clip) = motion else {
            return signbot::retarget::retarget_motion(spec, &HumanSkeleton::default(), motion)
                .map_err(|e| e.to_string());
        };
        let skeleton = match &self.model {
            None => HumanSkeleton::default(),
            Some(m) => {
                let n = clip.betas.len().min(m.shape_components());
                m.skeleton(&clip.betas[..n])
                    .map_err(|e| format!("smplx_model {}: {e}", m.file().display()))?
            }
        };
        if self.hands && !clip.flat_hand_mean && skeleton.hands_mean().is_none() {
            return Err(
                "the clip's hand poses are relative to the SMPL-X mean hand \
                 (flat_hand_mean = False) and the built-in skeleton carries no mean hand: pass \
                 smplx_model=PATH (SMPLX_NEUTRAL.npz), or hands=False to retarget the body only"
                    .into(),
            );
        }
        retarget_clip_full(
            spec,
            &skeleton,
            clip,
            &BodyRetargetOptions::default(),
            self.hands,
        )
        .map(|(reference, _report)| reference)
        .map_err(|e| e.to_string())
    }
}

/// Retargets a motion onto an embodiment (`smplx_model`: an SMPL-X model file for the clip's
/// shape and mean hands; `hands=False`: the body only).
#[pyfunction]
#[pyo3(signature = (embodiment, motion, smplx_model=None, hands=true))]
pub(crate) fn retarget(
    py: Python<'_>,
    embodiment: &PyEmbodiment,
    motion: &PyMotion,
    smplx_model: Option<PathBuf>,
    hands: bool,
) -> PyResult<PyReference> {
    let spec = &embodiment.spec;
    let how = How::new(smplx_model, hands)?;
    let reference = py
        .detach(|| how.retarget(spec, &motion.motion))
        .map_err(errors::retarget)?;
    Ok(PyReference { reference })
}

/// Why a file did not retarget: it could not be read, or the retargeter failed.
#[derive(Debug)]
enum FileFailure {
    Read(String),
    Retarget(String),
}

impl FileFailure {
    fn message(self) -> String {
        match self {
            Self::Read(m) | Self::Retarget(m) => m,
        }
    }

    fn into_py(self) -> PyErr {
        match self {
            Self::Read(m) => errors::motion(m),
            Self::Retarget(m) => errors::retarget(m),
        }
    }
}

/// Reads one motion file and retargets it; errors say which file.
fn retarget_one(
    spec: &EmbodimentSpec,
    how: &How,
    input: &std::path::Path,
) -> Result<RobotReference, FileFailure> {
    let motion = mio::read_motion(input).map_err(|e| FileFailure::Read(e.to_string()))?;
    how.retarget(spec, &motion)
        .map_err(|e| FileFailure::Retarget(format!("retargeting {}: {e}", input.display())))
}

/// Reads and retargets a motion file (`smplx_model`, `hands` as for [`retarget`]).
#[pyfunction]
#[pyo3(signature = (embodiment, path, smplx_model=None, hands=true))]
pub(crate) fn retarget_file(
    py: Python<'_>,
    embodiment: &PyEmbodiment,
    path: PathBuf,
    smplx_model: Option<PathBuf>,
    hands: bool,
) -> PyResult<PyReference> {
    let spec = &embodiment.spec;
    let how = How::new(smplx_model, hands)?;
    let reference = py
        .detach(|| retarget_one(spec, &how, &path))
        .map_err(FileFailure::into_py)?;
    Ok(PyReference { reference })
}

/// Retargets many files in parallel (all cores, without the GIL), writing `outputs[i]`
/// (binary references, atomically) from `inputs[i]`. Returns one entry per file: `None` when it
/// was written, else the error message; one file's failure does not stop the others
/// (`smplx_model`, read once, and `hands` as for [`retarget`]).
#[pyfunction]
#[pyo3(signature = (embodiment, inputs, outputs, smplx_model=None, hands=true))]
pub(crate) fn retarget_files(
    py: Python<'_>,
    embodiment: &PyEmbodiment,
    inputs: Vec<PathBuf>,
    outputs: Vec<PathBuf>,
    smplx_model: Option<PathBuf>,
    hands: bool,
) -> PyResult<Vec<Option<String>>> {
    if inputs.len() != outputs.len() {
        return Err(errors::argument(format!(
            "{} inputs and {} outputs",
            inputs.len(),
            outputs.len()
        )));
    }
    let spec = &embodiment.spec;
    let how = How::new(smplx_model, hands)?;
    Ok(py.detach(|| {
        inputs
            .par_iter()
            .zip(outputs.par_iter())
            .map(|(input, output)| {
                let reference = retarget_one(spec, &how, input).map_err(FileFailure::message)?;
                mio::write_reference(output, &reference, NativeFormat::Binary)
                    .map_err(|e| e.to_string())
            })
            .map(Result::err)
            .collect()
    }))
}
