//! Building the plugins the plugin tests load: the C backends of `sdk/plugin/tests/c_plugins/`
//! compiled with gcc against the generated header, and the workspace's Rust test plugins built by
//! cargo in the test's own profile.

use std::path::{Path, PathBuf};
use std::process::Command;

/// `sdk/plugin`, where the header and the C plugins live.
fn plugin_crate() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../plugin")
}

/// Compiles `sdk/plugin/tests/c_plugins/<source>` into the shared library `library`, with the
/// extra compiler arguments `extra` (e.g. `-DSBT_NAME="x"`).
///
/// # Panics
/// When gcc is not on the PATH or the compile fails (with gcc's messages).
pub fn compile_c_plugin(source: &str, library: &Path, extra: &[String]) {
    let sdk = plugin_crate();
    let output = Command::new("gcc")
        .args(["-std=c11", "-O2", "-shared", "-fPIC", "-fvisibility=hidden"])
        .args(extra)
        .arg(format!("-I{}", sdk.join("include").display()))
        .arg("-o")
        .arg(library)
        .arg(sdk.join("tests/c_plugins").join(source))
        .arg("-lm")
        .output()
        .unwrap_or_else(|e| panic!("cannot run gcc (it must be on the PATH): {e}"));
    assert!(
        output.status.success(),
        "gcc failed:\n{}",
        String::from_utf8_lossy(&output.stderr)
    );
}

/// Builds the workspace's cdylib package `package` with cargo, in this build's profile (debug or
/// release), and returns its shared library.
///
/// # Panics
/// When cargo fails or builds no shared library for the package.
pub fn build_rust_plugin(package: &str) -> PathBuf {
    let mut cargo = Command::new(env!("CARGO"));
    cargo.current_dir(env!("CARGO_MANIFEST_DIR")).args([
        "build",
        "-p",
        package,
        "--message-format=json-render-diagnostics",
    ]);
    if !cfg!(debug_assertions) {
        cargo.arg("--release");
    }
    let output = cargo
        .output()
        .unwrap_or_else(|e| panic!("cannot run cargo to build {package}: {e}"));
    assert!(
        output.status.success(),
        "cargo build -p {package} failed ({}):\n{}",
        output.status,
        String::from_utf8_lossy(&output.stderr)
    );
    let suffix = format!(".{}", std::env::consts::DLL_EXTENSION);
    String::from_utf8_lossy(&output.stdout)
        .lines()
        .filter_map(|line| serde_json::from_str::<serde_json::Value>(line).ok())
        .filter(|m| {
            m["reason"] == "compiler-artifact" && m["target"]["name"] == package.replace('-', "_")
        })
        .flat_map(|m| m["filenames"].as_array().cloned().unwrap_or_default())
        .filter_map(|f| f.as_str().map(PathBuf::from))
        .find(|f| f.to_string_lossy().ends_with(&suffix))
        .unwrap_or_else(|| panic!("cargo built no {suffix} library for {package}"))
}
