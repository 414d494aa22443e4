//! `signbot.Embodiment`: a robot by built-in name or manifest path.

use std::path::Path;
use std::sync::Arc;

use numpy::{
    PyArray1, PyArray2, PyArray3, PyArrayMethods, PyReadonlyArray1, PyUntypedArrayMethods,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use signbot::embodiment::{EmbodimentSpec, JointGroup};
use signbot::kinematics;

use crate::errors;

/// How a built-in embodiment is loaded.
type LoadFn = fn() -> Result<EmbodimentSpec, signbot::embodiment::ManifestError>;

/// The embodiments built into the package, by name.
pub(crate) const BUILTIN: &[(&str, LoadFn)] = &[
    ("h1", signbot_embodiment_h1::spec),
    ("w1", signbot_embodiment_w1::spec),
    ("linker_hand", signbot_embodiment_linker_hand::right),
    ("linker_hand_left", signbot_embodiment_linker_hand::left),
    ("linker_hand_l20", signbot_embodiment_linker_hand::l20),
];

/// Loads a built-in embodiment by name, else a manifest file.
pub(crate) fn load(name_or_path: &str) -> PyResult<EmbodimentSpec> {
    if let Some((_, load)) = BUILTIN.iter().find(|(n, _)| *n == name_or_path) {
        return load().map_err(errors::embodiment);
    }
    let path = Path::new(name_or_path);
    if !path.exists() {
        let names: Vec<&str> = BUILTIN.iter().map(|(n, _)| *n).collect();
        return Err(errors::embodiment(format!(
            "'{name_or_path}' is neither a built-in embodiment ({}) nor a manifest file",
            names.join(", ")
        )));
    }
    EmbodimentSpec::from_manifest_file(path).map_err(errors::embodiment)
}

/// A robot: its DoFs in the model's canonical order, limits, groups, keypoints and kinematics.
#[pyclass(name = "Embodiment", module = "signbot._native", frozen)]
#[derive(Debug, Clone)]
pub(crate) struct PyEmbodiment {
    pub(crate) spec: Arc<EmbodimentSpec>,
}

#[pymethods]
impl PyEmbodiment {
    /// `Embodiment("h1")` or `Embodiment("path/to/manifest.toml")`.
    #[new]
    fn new(name_or_path: &str) -> PyResult<Self> {
        Ok(Self {
            spec: Arc::new(load(name_or_path)?),
        })
    }

    /// Names of the built-in embodiments.
    #[staticmethod]
    fn builtin() -> Vec<&'static str> {
        BUILTIN.iter().map(|(n, _)| *n).collect()
    }

    #[getter]
    fn name(&self) -> &str {
        self.spec.name()
    }

    #[getter]
    fn description(&self) -> &str {
        self.spec.description()
    }

    /// Number of actuated DoFs.
    #[getter]
    fn dof(&self) -> usize {
        self.spec.model().dof()
    }

    #[getter]
    fn floating_base(&self) -> bool {
        self.spec.model().is_floating()
    }

    /// DoF names in the model's canonical order.
    #[getter]
    fn dof_names(&self) -> Vec<String> {
        self.spec.model().dof_names().map(str::to_owned).collect()
    }

    /// Position limits as (lower, upper) arrays [rad or m].
    #[getter]
    fn position_limits<'py>(
        &self,
        py: Python<'py>,
    ) -> (Bound<'py, PyArray1<f64>>, Bound<'py, PyArray1<f64>>) {
        let l = self.limits();
        (
            PyArray1::from_iter(py, l.iter().map(|l| l.lower)),
            PyArray1::from_iter(py, l.iter().map(|l| l.upper)),
        )
    }

    /// Velocity limits [rad/s or m/s].
    #[getter]
    fn velocity_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_iter(py, self.limits().iter().map(|l| l.velocity))
    }

    /// Effort limits [N·m or N].
    #[getter]
    fn effort_limits<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_iter(py, self.limits().iter().map(|l| l.effort))
    }

    /// The default joint positions [rad or m].
    #[getter]
    fn default_pose<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.spec.default_pose())
    }

    /// The joint groups the robot has: group name → DoF indices.
    #[getter]
    fn groups<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for g in JointGroup::ALL {
            let dofs = self.spec.group(g);
            if !dofs.is_empty() {
                d.set_item(g.key(), dofs)?;
            }
        }
        Ok(d)
    }

    /// Keypoint names, in the order of forward_kinematics' rows.
    #[getter]
    fn keypoint_names(&self) -> Vec<String> {
        self.spec
            .keypoints()
            .iter()
            .map(|k| k.name.clone())
            .collect()
    }

    /// Control and physics rates [Hz].
    #[getter]
    fn control_hz(&self) -> f64 {
        self.spec.rates().control_hz
    }

    #[getter]
    fn physics_hz(&self) -> f64 {
        self.spec.rates().physics_hz
    }

    /// Total mass [kg].
    #[getter]
    fn total_mass(&self) -> f64 {
        self.spec.summary().total_mass
    }

    /// World positions [m] of the keypoints, shape (K, 3), for joint positions `q` (dof,) with
    /// the root at `root_position` (3,) and `root_orientation_xyzw` (4,) (default: the default
    /// configuration's root).
    #[pyo3(signature = (q, root_position=None, root_orientation_xyzw=None))]
    fn forward_kinematics<'py>(
        &self,
        py: Python<'py>,
        q: PyReadonlyArray1<'py, f64>,
        root_position: Option<PyReadonlyArray1<'py, f64>>,
        root_orientation_xyzw: Option<PyReadonlyArray1<'py, f64>>,
    ) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let model = self.spec.model();
        let q = q.as_slice()?;
        if q.len() != model.dof() {
            return Err(errors::argument(format!(
                "q has {} values, the embodiment {} DoFs",
                q.len(),
                model.dof()
            )));
        }
        let mut config = self.spec.default_configuration();
        config[model.q_offset()..].copy_from_slice(q);
        for (what, array, range) in [
            ("root_position", &root_position, 0..3),
            ("root_orientation_xyzw", &root_orientation_xyzw, 3..7),
        ] {
            if let Some(a) = array {
                let a = a.as_slice()?;
                if !model.is_floating() {
                    return Err(errors::argument(format!(
                        "{what} given, but '{}' has a fixed base",
                        self.spec.name()
                    )));
                }
                if a.len() != range.len() {
                    return Err(errors::argument(format!(
                        "{what} has {} values, expected {}",
                        a.len(),
                        range.len()
                    )));
                }
                config[range].copy_from_slice(a);
            }
        }
        let mut data = model.data();
        kinematics::forward_kinematics(model, &mut data, &config).map_err(errors::argument)?;
        let rows: Vec<Vec<f64>> = self
            .spec
            .keypoints()
            .iter()
            .map(|k| k.position(model, &data).as_slice().to_vec())
            .collect();
        PyArray2::from_vec2(py, &rows).map_err(errors::argument)
    }

    fn __repr__(&self) -> String {
        format!(
            "Embodiment('{}', dof={}, keypoints={})",
            self.spec.name(),
            self.spec.model().dof(),
            self.spec.keypoints().len()
        )
    }
}

impl PyEmbodiment {
    fn limits(&self) -> Vec<signbot::model::JointLimits> {
        let model = self.spec.model();
        model
            .dof_joints()
            .iter()
            .map(|&j| model.joints()[j].limits)
            .collect()
    }
}

/// A flat array reshaped to (frames, width) for Python.
pub(crate) fn frames2<'py>(
    py: Python<'py>,
    data: &[f64],
    width: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    let frames = data.len().checked_div(width).unwrap_or(0);
    PyArray1::from_slice(py, data)
        .reshape([frames, width])
        .map_err(errors::argument)
}

/// A flat array reshaped to (frames, count, 3) for Python.
pub(crate) fn frames3<'py>(
    py: Python<'py>,
    data: &[f64],
    count: usize,
) -> PyResult<Bound<'py, PyArray3<f64>>> {
    let frames = data.len().checked_div(count * 3).unwrap_or(0);
    PyArray1::from_slice(py, data)
        .reshape([frames, count, 3])
        .map_err(errors::argument)
}

/// The values of a C-contiguous or any array, as a flat vector, with its shape checked.
pub(crate) fn flat<'py, T: numpy::Element + Copy>(
    what: &str,
    a: &Bound<'py, numpy::PyArrayDyn<T>>,
    width: usize,
) -> PyResult<Vec<T>> {
    let shape = a.shape().to_vec();
    let ok = match shape.len() {
        1 => width == 0 || shape[0] % width.max(1) == 0,
        _ => shape[1..].iter().product::<usize>() == width || width == 0,
    };
    if !ok {
        return Err(errors::argument(format!(
            "{what} has shape {shape:?}, expected rows of {width} values"
        )));
    }
    let ro = a.readonly();
    Ok(ro.as_array().iter().copied().collect())
}
