//! URDF mesh filenames to files, as ROS resolves them.
//!
//! Here, not in `signbot-mesh-io`, because a [`WorldSpec`](crate::sim::WorldSpec) carries its
//! locator to the backends, which find a robot's collision meshes only when they need them.

use std::path::{Component, Path, PathBuf};

use serde::{Deserialize, Serialize};

/// Why a mesh filename names no file here.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MeshPathError {
    /// A `package://` name found in none of the search folders.
    #[error(
        "mesh '{filename}': package '{package}' is in none of the search folders [{}] \
         (add its parent folder with --package-path or {PACKAGE_PATH_ENV})",
        searched.iter().map(|p| p.display().to_string()).collect::<Vec<_>>().join(", ")
    )]
    PackageNotFound {
        /// The filename as the URDF writes it.
        filename: String,
        /// The package.
        package: String,
        /// The folders searched.
        searched: Vec<PathBuf>,
    },
    /// The file the filename names does not exist.
    #[error("mesh '{filename}': {} does not exist", path.display())]
    Missing {
        /// The filename as the URDF writes it.
        filename: String,
        /// Where it was looked for.
        path: PathBuf,
    },
    /// A filename this locator cannot turn into a path (an empty one, a URL scheme other than
    /// `package://` and `file://`, a relative path without the URDF's folder, `..` out of a
    /// package).
    #[error("mesh '{filename}': {detail}")]
    BadFilename {
        /// The filename as the URDF writes it.
        filename: String,
        /// What is wrong.
        detail: String,
    },
}

/// The environment variable of the package search list (folders separated by `:`), as ROS 1's.
pub const PACKAGE_PATH_ENV: &str = "ROS_PACKAGE_PATH";

/// Finds the file of a URDF `<mesh filename>`.
///
/// - `package://NAME/REST`: the first search folder that is itself named `NAME`, or holds a
///   folder `NAME` (ROS's package folders, each holding a `package.xml`, or a description
///   folder copied as is), then `REST` inside it. `REST` may not leave the package with `..`.
/// - `file:///abs/path` and absolute paths: as they are.
/// - Relative paths: against the URDF's folder.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MeshLocator {
    urdf_dir: Option<PathBuf>,
    package_paths: Vec<PathBuf>,
}

impl MeshLocator {
    /// A locator for a URDF in `urdf_dir` (`None` for URDF text from elsewhere) with these
    /// package search folders, in order. The URDF's folder and its parent are searched for
    /// packages after them (a description checked out as `NAME/urdf/robot.urdf` finds
    /// `package://NAME/meshes/…`).
    pub fn new(urdf_dir: Option<PathBuf>, package_paths: Vec<PathBuf>) -> Self {
        Self {
            urdf_dir,
            package_paths,
        }
    }

    /// [`MeshLocator::new`] with `extra` folders first, then those of [`PACKAGE_PATH_ENV`].
    pub fn with_env(urdf_dir: Option<PathBuf>, extra: Vec<PathBuf>) -> Self {
        let mut paths = extra;
        if let Some(list) = std::env::var_os(PACKAGE_PATH_ENV) {
            paths.extend(std::env::split_paths(&list).filter(|p| !p.as_os_str().is_empty()));
        }
        Self::new(urdf_dir, paths)
    }

    /// The folders searched for packages, in order.
    pub fn search_folders(&self) -> Vec<PathBuf> {
        let mut folders = self.package_paths.clone();
        if let Some(dir) = &self.urdf_dir {
            folders.extend(dir.ancestors().take(3).map(Path::to_path_buf));
        }
        folders
    }

    /// The file `filename` names; it must exist.
    pub fn locate(&self, filename: &str) -> Result<PathBuf, MeshPathError> {
        let bad = |detail: &str| MeshPathError::BadFilename {
            filename: filename.to_owned(),
            detail: detail.to_owned(),
        };
        if filename.trim().is_empty() {
            return Err(bad("empty filename"));
        }
        let path = if let Some(rest) = filename.strip_prefix("package://") {
            let (package, inner) = rest
                .split_once('/')
                .ok_or_else(|| bad("package:// without a path inside the package"))?;
            if package.is_empty() || package == "." || package == ".." {
                return Err(bad("package:// without a package name"));
            }
            let inner = Path::new(inner);
            if inner
                .components()
                .any(|c| !matches!(c, Component::Normal(_) | Component::CurDir))
            {
                return Err(bad(
                    "the path inside the package must stay inside it (no '..', no root)",
                ));
            }
            let searched = self.search_folders();
            let root = searched
                .iter()
                .find_map(|folder| {
                    if folder.file_name().is_some_and(|n| n == package) && folder.is_dir() {
                        Some(folder.clone())
                    } else {
                        let candidate = folder.join(package);
                        candidate.is_dir().then_some(candidate)
                    }
                })
                .ok_or_else(|| MeshPathError::PackageNotFound {
                    filename: filename.to_owned(),
                    package: package.to_owned(),
                    searched: searched.clone(),
                })?;
            root.join(inner)
        } else if let Some(rest) = filename.strip_prefix("file://") {
            PathBuf::from(rest)
        } else if filename.contains("://") {
            return Err(bad(
                "only package:// and file:// URLs name files (download remote meshes first)",
            ));
        } else {
            let p = PathBuf::from(filename);
            if p.is_absolute() {
                p
            } else {
                self.urdf_dir
                    .as_ref()
                    .ok_or_else(|| bad("a relative path, and the URDF's folder is not known"))?
                    .join(p)
            }
        };
        if path.is_file() {
            Ok(path)
        } else {
            Err(MeshPathError::Missing {
                filename: filename.to_owned(),
                path,
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Tree(PathBuf);

    impl Tree {
        fn new(tag: &str) -> Self {
            let root =
                std::env::temp_dir().join(format!("signbot-locate-{tag}-{}", std::process::id()));
            std::fs::create_dir_all(root.join("ws/src/my_robot/meshes")).unwrap();
            std::fs::create_dir_all(root.join("ws/src/my_robot/urdf")).unwrap();
            std::fs::write(root.join("ws/src/my_robot/meshes/foot.stl"), b"x").unwrap();
            Self(root)
        }
    }

    impl Drop for Tree {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    #[test]
    fn package_urls_search_the_list_then_the_urdf_folder() {
        let t = Tree::new("pkg");
        let want = t.0.join("ws/src/my_robot/meshes/foot.stl");
        // The folder holding the package.
        let l = MeshLocator::new(None, vec![t.0.join("ws/src")]);
        assert_eq!(
            l.locate("package://my_robot/meshes/foot.stl").unwrap(),
            want
        );
        // The package folder itself.
        let l = MeshLocator::new(None, vec![t.0.join("ws/src/my_robot")]);
        assert_eq!(
            l.locate("package://my_robot/meshes/foot.stl").unwrap(),
            want
        );
        // Nothing given: found from the URDF's own folder (my_robot/urdf/robot.urdf).
        let l = MeshLocator::new(Some(t.0.join("ws/src/my_robot/urdf")), vec![]);
        assert_eq!(
            l.locate("package://my_robot/meshes/foot.stl").unwrap(),
            want
        );
    }

    #[test]
    fn a_missing_package_names_the_folders_searched() {
        let t = Tree::new("missing");
        let l = MeshLocator::new(None, vec![t.0.join("ws")]);
        let e = l
            .locate("package://other_robot/meshes/foot.stl")
            .unwrap_err();
        let text = e.to_string();
        assert!(matches!(e, MeshPathError::PackageNotFound { .. }), "{text}");
        assert!(
            text.contains("other_robot") && text.contains("ws"),
            "{text}"
        );
        assert!(text.contains("--package-path"), "{text}");
    }

    #[test]
    fn relative_absolute_and_file_urls() {
        let t = Tree::new("rel");
        let urdf_dir = t.0.join("ws/src/my_robot/urdf");
        let want = t.0.join("ws/src/my_robot/meshes/foot.stl");
        let l = MeshLocator::new(Some(urdf_dir), vec![]);
        assert_eq!(
            l.locate("../meshes/foot.stl").unwrap(),
            t.0.join("ws/src/my_robot/urdf/../meshes/foot.stl")
        );
        assert_eq!(l.locate(want.to_str().unwrap()).unwrap(), want);
        assert_eq!(
            l.locate(&format!("file://{}", want.display())).unwrap(),
            want
        );
        assert!(matches!(
            l.locate("meshes/none.stl"),
            Err(MeshPathError::Missing { .. })
        ));
    }

    #[test]
    fn filenames_that_name_no_file_here_are_refused() {
        let t = Tree::new("bad");
        let l = MeshLocator::new(None, vec![t.0.join("ws/src")]);
        for f in [
            "",
            "package://",
            "package://my_robot",
            "package://my_robot/../../../etc/passwd",
            "package:///abs",
            "https://example.com/foot.stl",
            "meshes/foot.stl",
        ] {
            assert!(
                matches!(l.locate(f), Err(MeshPathError::BadFilename { .. })),
                "{f:?}: {:?}",
                l.locate(f)
            );
        }
    }
}
