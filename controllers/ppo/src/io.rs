//! File output: atomic writes (temp file in the same directory, then rename) and the f32
//! safetensors files used by checkpoints and the policy export.

use std::collections::HashMap;
use std::path::Path;

use safetensors::tensor::{Dtype, SafeTensors, TensorView};

use crate::PpoError;

/// Writes `bytes` to `path` atomically ([`signbot::fs::write_atomically`]).
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), PpoError> {
    signbot::fs::write_atomically(path, bytes).map_err(|e| PpoError::io(path, e))
}

/// One named f32 tensor to write.
pub(crate) struct NamedTensor<'a> {
    pub(crate) name: String,
    pub(crate) shape: Vec<usize>,
    pub(crate) data: &'a [f32],
}

/// A loaded f32 tensor.
#[derive(Debug, Clone)]
pub(crate) struct LoadedTensor {
    pub(crate) shape: Vec<usize>,
    pub(crate) data: Vec<f32>,
}

/// Writes f32 tensors (little endian) and string metadata as one safetensors file, atomically.
pub(crate) fn write_safetensors(
    path: &Path,
    tensors: &[NamedTensor<'_>],
    metadata: HashMap<String, String>,
) -> Result<(), PpoError> {
    let bytes: Vec<Vec<u8>> = tensors
        .iter()
        .map(|t| t.data.iter().flat_map(|x| x.to_le_bytes()).collect())
        .collect();
    let mut views = Vec::with_capacity(tensors.len());
    for (t, b) in tensors.iter().zip(&bytes) {
        let view = TensorView::new(Dtype::F32, t.shape.clone(), b)
            .map_err(|e| PpoError::format(path, format!("tensor '{}': {e}", t.name)))?;
        views.push((t.name.clone(), view));
    }
    let out = safetensors::serialize(views, Some(metadata))
        .map_err(|e| PpoError::format(path, e.to_string()))?;
    write_atomic(path, &out)
}

/// A file's tensors by name and its string metadata.
pub(crate) type Loaded = (HashMap<String, LoadedTensor>, HashMap<String, String>);

/// Reads every tensor (all must be f32, every value finite) and the metadata of a safetensors
/// file (a regular file within the input limit: a device or a FIFO is refused before reading).
pub(crate) fn read_safetensors(path: &Path) -> Result<Loaded, PpoError> {
    use signbot::limits::{max_input_bytes, read_bounded, InputError};
    let buf = read_bounded(path, max_input_bytes()).map_err(|e| match e {
        InputError::Io { source, .. } => PpoError::io(path, source),
        // Its message names the path already: say only what is wrong.
        e => PpoError::format(
            path,
            e.to_string()
                .trim_start_matches(&format!("{}: ", path.display()))
                .to_owned(),
        ),
    })?;
    let st = SafeTensors::deserialize(&buf)
        .map_err(|e| PpoError::format(path, format!("not a safetensors file: {e}")))?;
    let (_, meta) = SafeTensors::read_metadata(&buf)
        .map_err(|e| PpoError::format(path, format!("not a safetensors file: {e}")))?;
    let metadata = meta.metadata().clone().unwrap_or_default();
    let mut out = HashMap::new();
    for (name, view) in st.tensors() {
        if view.dtype() != Dtype::F32 {
            return Err(PpoError::format(
                path,
                format!("tensor '{name}' is {:?}, expected F32", view.dtype()),
            ));
        }
        let data: Vec<f32> = view
            .data()
            .chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect();
        // A NaN or infinite weight makes every action NaN (or the PD targets absurd): refuse
        // the file, naming the tensor, rather than run a robot on it.
        if let Some(i) = data.iter().position(|x| !x.is_finite()) {
            return Err(PpoError::format(
                path,
                format!(
                    "tensor '{name}' holds a non-finite value ({}) at index {i}; the file is damaged or was written by a diverged training",
                    data[i]
                ),
            ));
        }
        out.insert(
            name,
            LoadedTensor {
                shape: view.shape().to_vec(),
                data,
            },
        );
    }
    Ok((out, metadata))
}

/// Takes the tensor `name` out of a loaded file, checking its shape.
pub(crate) fn take_tensor(
    path: &Path,
    tensors: &mut HashMap<String, LoadedTensor>,
    name: &str,
    shape: &[usize],
) -> Result<Vec<f32>, PpoError> {
    let t = tensors
        .remove(name)
        .ok_or_else(|| PpoError::format(path, format!("tensor '{name}' is missing")))?;
    if t.shape != shape {
        return Err(PpoError::format(
            path,
            format!(
                "tensor '{name}' has shape {:?}, the network needs {:?}",
                t.shape, shape
            ),
        ));
    }
    Ok(t.data)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn safetensors_round_trip_and_atomic_write() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("t.safetensors");
        let a = [1.0f32, -2.5, 3.25, f32::MIN_POSITIVE, 7.0, 8.0];
        let meta = HashMap::from([("k".to_string(), "v".to_string())]);
        write_safetensors(
            &path,
            &[NamedTensor {
                name: "a".into(),
                shape: vec![2, 3],
                data: &a,
            }],
            meta.clone(),
        )
        .unwrap();
        let (mut t, m) = read_safetensors(&path).unwrap();
        assert_eq!(m, meta);
        assert_eq!(take_tensor(&path, &mut t.clone(), "a", &[2, 3]).unwrap(), a);
        let err = take_tensor(&path, &mut t, "a", &[3, 2]).unwrap_err();
        assert!(err.to_string().contains("t.safetensors"), "{err}");
        // Only the final file is left behind.
        let names: Vec<_> = std::fs::read_dir(dir.path()).unwrap().collect();
        assert_eq!(names.len(), 1);
        // A write into a missing directory names the file and leaves nothing.
        let bad = dir.path().join("missing").join("x.csv");
        let err = write_atomic(&bad, b"x").unwrap_err();
        assert!(
            matches!(err, PpoError::Io { ref path, .. } if path == &bad),
            "{err}"
        );
        std::fs::write(&path, b"garbage").unwrap();
        let err = read_safetensors(&path).unwrap_err();
        assert!(matches!(err, PpoError::Format { .. }), "{err}");
    }

    #[test]
    fn nan_or_infinite_weights_are_refused_with_the_tensor_name() {
        let dir = tempfile::tempdir().unwrap();
        for bad in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY] {
            let path = dir.path().join("policy.safetensors");
            let fine = [1.0f32, 2.0];
            let weights = [0.5f32, bad, 0.25];
            write_safetensors(
                &path,
                &[
                    NamedTensor {
                        name: "actor.0.bias".into(),
                        shape: vec![2],
                        data: &fine,
                    },
                    NamedTensor {
                        name: "actor.0.weight".into(),
                        shape: vec![3],
                        data: &weights,
                    },
                ],
                HashMap::new(),
            )
            .unwrap();
            let err = read_safetensors(&path).unwrap_err().to_string();
            assert!(
                err.contains("'actor.0.weight'") && err.contains("non-finite"),
                "{err}"
            );
        }
    }

    #[cfg(unix)]
    #[test]
    fn a_device_as_policy_file_is_refused_before_reading() {
        let err = read_safetensors(Path::new("/dev/zero")).unwrap_err();
        assert!(err.to_string().contains("character device"), "{err}");
    }
}
