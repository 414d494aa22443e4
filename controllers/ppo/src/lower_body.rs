//! A trained lower body on disk: `lower_body.json` (what the policy reads, how its actions become
//! targets, the base under them) beside the policy file. `signbot train` writes it; `signbot run`,
//! `signbot eval`, `signbot chat` and the examples load it with [`load_lower_body`], and find an
//! embodiment's default one with [`find_policy`].

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use signbot::control::observation::ObservationLayout;
use signbot::control::policy::{ActionConfig, PolicyLowerBody};
use signbot::control::LowerBodyController;
use signbot::embodiment::EmbodimentSpec;
use signbot::limits;

use crate::sim_env::LowerBase;
use crate::{PpoError, PpoPolicy};

/// The name of the lower-body description in a policy directory.
pub const LOWER_BODY_FILE: &str = "lower_body.json";

/// How a trained lower body is put together: shipped next to the policy file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct LowerBodyFile {
    /// The embodiment it was trained for.
    pub embodiment: String,
    /// The backend it was trained on.
    pub backend: String,
    /// The policy file, relative to this file.
    pub policy: String,
    /// The observation layout the policy reads.
    pub layout: ObservationLayout,
    /// How its actions become targets.
    pub action: ActionConfig,
    /// The base under the actions.
    pub base: LowerBase,
}

impl LowerBodyFile {
    /// Reads `dir/lower_body.json`: a regular file of at most [`limits::MAX_TEXT_BYTES`] (a
    /// device, a FIFO, a folder or a larger file is refused before it is read).
    pub fn read(dir: &Path) -> Result<Self, PpoError> {
        let path = dir.join(LOWER_BODY_FILE);
        let text = limits::read_to_string_bounded(&path, limits::MAX_TEXT_BYTES).map_err(|e| {
            match e {
                limits::InputError::Io { source, .. } => PpoError::io(&path, source),
                // Its message names the path already: say only what is wrong.
                e => PpoError::format(
                    &path,
                    e.to_string()
                        .trim_start_matches(&format!("{}: ", path.display()))
                        .to_owned(),
                ),
            }
        })?;
        serde_json::from_str(&text).map_err(|e| PpoError::format(&path, e.to_string()))
    }
}

/// Whether `dir` holds a trained lower body (its `lower_body.json`).
pub fn has_lower_body(dir: &Path) -> bool {
    dir.join(LOWER_BODY_FILE).is_file()
}

/// The environment variable listing where trained lower bodies are (`:`-separated, `;` on
/// Windows): each entry is a policy directory or a folder of them, one `<embodiment>/` each.
pub const POLICY_PATH_ENV: &str = "SIGNBOT_POLICY_PATH";

/// The folder of trained lower bodies (one `<embodiment>/` each) searched for beside the
/// executable, as the repository's `policies/`.
pub const POLICIES_DIR: &str = "policies";

/// How many directories above the executable's own are searched for [`POLICIES_DIR`]: three
/// reach a checkout's root from `target/<profile>/deps/` and `target/<profile>/examples/`.
pub const EXECUTABLE_ANCESTORS: usize = 3;

/// The places [`find_policy`] searches, in order: the entries of [`POLICY_PATH_ENV`], then
/// [`POLICIES_DIR`] in the running executable's directory and in the [`EXECUTABLE_ANCESTORS`]
/// directories above it.
pub fn policy_search_path() -> Vec<PathBuf> {
    let mut places: Vec<PathBuf> = std::env::var_os(POLICY_PATH_ENV)
        .map(|v| {
            std::env::split_paths(&v)
                .filter(|p| !p.as_os_str().is_empty())
                .collect()
        })
        .unwrap_or_default();
    if let Some(dir) = std::env::current_exe()
        .ok()
        .as_deref()
        .and_then(Path::parent)
    {
        places.extend(
            dir.ancestors()
                .take(1 + EXECUTABLE_ANCESTORS)
                .map(|d| d.join(POLICIES_DIR)),
        );
    }
    places
}

/// The directory of `embodiment`'s default trained lower body: the first place of
/// [`policy_search_path`] that holds one (so a checkout's `target/release/signbot` finds the
/// repository's `policies/h1`, and an installed binary the `policies/` installed beside it).
/// `None` when no place does; what then stands in for the policy is the caller's choice.
pub fn find_policy(embodiment: &str) -> Option<PathBuf> {
    find_policy_in(embodiment, &policy_search_path())
}

/// [`find_policy`] over the given places: a place is the policy directory itself when its
/// `lower_body.json` is for `embodiment`, else its `<embodiment>/` sub-directory is tried.
pub fn find_policy_in(embodiment: &str, places: &[PathBuf]) -> Option<PathBuf> {
    places.iter().find_map(|place| {
        if LowerBodyFile::read(place).is_ok_and(|f| f.embodiment == embodiment) {
            return Some(place.clone());
        }
        let dir = place.join(embodiment);
        has_lower_body(&dir).then_some(dir)
    })
}

/// The trained lower body in `dir` (its `lower_body.json` and policy file) for `spec`: the
/// policy, its observation layout and action mapping, on its base (if it is a residual policy).
/// A policy trained for another embodiment is refused with both names.
pub fn load_lower_body(
    dir: &Path,
    spec: &EmbodimentSpec,
) -> Result<Box<dyn LowerBodyController>, PpoError> {
    let file = LowerBodyFile::read(dir)?;
    let path = dir.join(LOWER_BODY_FILE);
    if file.embodiment != spec.name() {
        return Err(PpoError::format(
            &path,
            format!("trained for '{}', not '{}'", file.embodiment, spec.name()),
        ));
    }
    let policy_path = dir.join(&file.policy);
    let policy = PpoPolicy::load(&policy_path)?;
    let lower = PolicyLowerBody::new("ppo", Box::new(policy), spec, &file.layout, &file.action)
        .map_err(|e| PpoError::format(&policy_path, e.to_string()))?;
    let base = file
        .base
        .build(spec)
        .map_err(|e| PpoError::format(&path, e.to_string()))?;
    Ok(match base {
        Some(base) => Box::new(lower.with_base(base)),
        None => Box::new(lower),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The shipped H1 description: a real `lower_body.json` to copy into the search places.
    const H1_LOWER_BODY: &str = include_str!("../../../policies/h1/lower_body.json");

    fn policy_dir_in(parent: &Path, name: &str) -> PathBuf {
        let dir = parent.join(name);
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::write(dir.join(LOWER_BODY_FILE), H1_LOWER_BODY).unwrap();
        dir
    }

    #[test]
    fn find_policy_takes_the_first_place_with_the_embodiment_folder() {
        let tmp = tempfile::tempdir().unwrap();
        let (first, second, empty) = (
            tmp.path().join("first"),
            tmp.path().join("second"),
            tmp.path().join("empty"),
        );
        let h1 = policy_dir_in(&second, "h1");
        policy_dir_in(&first, "other");
        let places = [empty.clone(), first.clone(), second.clone()];
        assert_eq!(find_policy_in("h1", &places), Some(h1));
        let found_first = policy_dir_in(&first, "h1");
        assert_eq!(find_policy_in("h1", &places), Some(found_first));
        assert_eq!(find_policy_in("w1", &places), None);
        assert_eq!(find_policy_in("h1", &[empty]), None);
    }

    #[test]
    fn find_policy_takes_a_policy_directory_only_for_its_own_embodiment() {
        let tmp = tempfile::tempdir().unwrap();
        // A directory written by `signbot train --embodiment h1 --out trained/`.
        let trained = policy_dir_in(tmp.path(), "trained");
        let places = [trained.clone()];
        assert_eq!(find_policy_in("h1", &places), Some(trained.clone()));
        assert_eq!(find_policy_in("w1", &places), None);
        let w1 = policy_dir_in(&trained, "w1");
        assert_eq!(find_policy_in("w1", &places), Some(w1));
    }

    #[test]
    fn policy_search_path_ends_with_policies_beside_the_executable_and_above_it() {
        let exe_dir = std::env::current_exe()
            .unwrap()
            .parent()
            .unwrap()
            .to_owned();
        let beside: Vec<PathBuf> = exe_dir
            .ancestors()
            .take(1 + EXECUTABLE_ANCESTORS)
            .map(|d| d.join(POLICIES_DIR))
            .collect();
        let places = policy_search_path();
        assert!(places.ends_with(&beside), "{places:?}");
        // Unit tests run from target/<profile>/deps: with the target directory in the checkout
        // (no CARGO_TARGET_DIR elsewhere), the repository's policies/ is one of the places.
        let checkout = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../..")
            .canonicalize()
            .unwrap();
        if exe_dir.canonicalize().unwrap().starts_with(&checkout) {
            assert!(
                find_policy_in("h1", &beside).is_some_and(
                    |d| d.canonicalize().unwrap() == checkout.join(POLICIES_DIR).join("h1")
                ),
                "{places:?}"
            );
        }
    }
}
