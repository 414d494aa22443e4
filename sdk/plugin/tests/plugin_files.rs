//! Files that are not complete plugins for this machine are refused by `Plugin::load` with an
//! error naming the file and what is wrong, before the dynamic loader maps them: a truncated
//! library (whose segments reach past the end of the file) would otherwise kill the process
//! with SIGBUS, and a bad file on the search path would take every command that lists plugins
//! down with it.
//!
//! The plugins are real ones: the C backend `sdk/plugin/tests/c_plugins/joints.c`, compiled here
//! with `gcc -shared -fPIC`, and the Rust test plugin `signbot-test-plugin-panicking`, built with
//! cargo. Needs `gcc` on the PATH. Linux only: the checks read ELF headers.

#![cfg(target_os = "linux")]

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use signbot_plugin::{discover, Plugin, PluginError, PluginKind};

/// This test process's own directory under cargo's target/tmp.
fn out_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
            .join(format!("plugin_files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        std::fs::canonicalize(&dir).unwrap()
    })
}

/// The C backend `joints.c`, compiled once per test process.
fn c_plugin() -> &'static Path {
    static LIBRARY: OnceLock<PathBuf> = OnceLock::new();
    LIBRARY.get_or_init(|| {
        let library = out_dir().join(format!(
            "{}sbt_files_joints.{}",
            std::env::consts::DLL_PREFIX,
            std::env::consts::DLL_EXTENSION
        ));
        signbot_testing::plugins::compile_c_plugin("joints.c", &library, &[]);
        library
    })
}

/// The Rust test plugin `signbot-test-plugin-panicking`, built with cargo in this profile.
fn rust_plugin() -> &'static Path {
    static LIBRARY: OnceLock<PathBuf> = OnceLock::new();
    LIBRARY.get_or_init(|| {
        signbot_testing::plugins::build_rust_plugin("signbot-test-plugin-panicking")
    })
}

/// Writes `bytes` to `<out_dir>/<name>` and returns its path.
fn write(name: &str, bytes: &[u8]) -> PathBuf {
    let path = out_dir().join(name);
    std::fs::write(&path, bytes).unwrap();
    path
}

/// The first `len` bytes of `library`, as `<name>.so`.
fn truncated_copy(library: &Path, name: &str, len: usize) -> PathBuf {
    let bytes = std::fs::read(library).unwrap();
    assert!(
        len < bytes.len(),
        "{} is only {} bytes",
        library.display(),
        bytes.len()
    );
    write(
        &format!("{name}.{}", std::env::consts::DLL_EXTENSION),
        &bytes[..len],
    )
}

/// A copy of `library` with `patch` applied to its bytes, as `<name>.so`.
fn patched_copy(library: &Path, name: &str, patch: impl FnOnce(&mut Vec<u8>)) -> PathBuf {
    let mut bytes = std::fs::read(library).unwrap();
    patch(&mut bytes);
    write(
        &format!("{name}.{}", std::env::consts::DLL_EXTENSION),
        &bytes,
    )
}

fn assert_names_file(err: &PluginError, path: &Path) {
    let path = std::fs::canonicalize(path).unwrap();
    let message = err.to_string();
    assert!(
        message.contains(&path.display().to_string()),
        "the error does not name {}: {message}",
        path.display()
    );
}

/// After a refusal, the host still loads the good plugin and makes a backend of it.
fn assert_host_alive() {
    let plugin = Plugin::load(c_plugin()).unwrap();
    assert_eq!(plugin.info().kind, PluginKind::Backend);
    plugin.backend().unwrap();
}

/// A truncated library is a `Truncated` error naming the file, what reaches past its end and
/// both lengths.
fn assert_truncated(path: &Path, len: usize) -> String {
    let err = Plugin::load(path).unwrap_err();
    match &err {
        PluginError::Truncated { end, size, .. } => {
            assert_eq!(*size, len as u64, "{err}");
            assert!(*end > *size, "{err}");
        }
        other => panic!("not a truncation error: {other:?}"),
    }
    assert_names_file(&err, path);
    let message = err.to_string();
    assert!(message.contains("truncated: "), "{message}");
    assert!(
        message.contains(&format!("file is {len} bytes")),
        "{message}"
    );
    message
}

#[test]
fn a_truncated_c_plugin_is_refused_before_the_loader_maps_it() {
    // 8000 of its ~20000 bytes: the program headers are whole, the segments they map are not
    // (the dynamic loader dies of SIGBUS on this file).
    let path = truncated_copy(c_plugin(), "c_truncated_8000", 8000);
    let message = assert_truncated(&path, 8000);
    assert!(message.contains("segment"), "{message}");
    assert_host_alive();
}

#[test]
fn a_truncated_rust_plugin_is_refused_before_the_loader_maps_it() {
    let path = truncated_copy(rust_plugin(), "rust_truncated_20000", 20000);
    let message = assert_truncated(&path, 20000);
    assert!(message.contains("segment"), "{message}");
    let half = std::fs::metadata(rust_plugin()).unwrap().len() as usize / 2;
    let path = truncated_copy(rust_plugin(), "rust_truncated_half", half);
    assert_truncated(&path, half);
    assert_host_alive();
}

#[test]
fn a_plugin_missing_only_its_last_byte_is_refused_as_truncated() {
    // The section header table ends the file: the loader would not notice, the check does.
    let len = std::fs::metadata(c_plugin()).unwrap().len() as usize - 1;
    let path = truncated_copy(c_plugin(), "c_truncated_last_byte", len);
    let message = assert_truncated(&path, len);
    assert!(message.contains("section header table"), "{message}");
    assert_host_alive();
}

#[test]
fn a_file_cut_inside_the_elf_header_is_refused_as_truncated() {
    let path = truncated_copy(c_plugin(), "c_truncated_40", 40);
    let message = assert_truncated(&path, 40);
    assert!(message.contains("ELF header ends at byte 64"), "{message}");
    assert_host_alive();
}

#[test]
fn an_empty_file_named_so_is_refused() {
    let path = write(&format!("empty.{}", std::env::consts::DLL_EXTENSION), b"");
    let err = Plugin::load(&path).unwrap_err();
    assert!(matches!(err, PluginError::NotALibrary { .. }), "{err:?}");
    assert_names_file(&err, &path);
    assert!(err.to_string().contains("empty (0 bytes)"), "{err}");
    assert_host_alive();
}

#[test]
fn a_text_file_named_so_is_refused_as_not_elf() {
    let path = write(
        &format!("text.{}", std::env::consts::DLL_EXTENSION),
        b"this is not a library\n",
    );
    let err = Plugin::load(&path).unwrap_err();
    assert!(matches!(err, PluginError::NotALibrary { .. }), "{err:?}");
    assert_names_file(&err, &path);
    assert!(
        err.to_string()
            .contains("not an ELF file (it starts with bytes 74 68 69 73"),
        "{err}"
    );
    assert_host_alive();
}

#[test]
fn a_directory_is_refused_as_not_a_regular_file() {
    let dir = out_dir().join(format!("dir.{}", std::env::consts::DLL_EXTENSION));
    std::fs::create_dir_all(&dir).unwrap();
    let err = Plugin::load(&dir).unwrap_err();
    assert!(matches!(err, PluginError::NotALibrary { .. }), "{err:?}");
    assert_names_file(&err, &dir);
    assert!(err.to_string().contains("it is a folder"), "{err}");
}

#[cfg(unix)]
#[test]
fn a_device_is_refused_naming_its_kind_before_it_is_opened() {
    // Opening a device or a FIFO could block or have effects: the kind is read from the metadata
    // and named, as every other input of signbot is (signbot_core::limits::non_regular_kind).
    let err = Plugin::load("/dev/null").unwrap_err();
    assert!(matches!(err, PluginError::NotALibrary { .. }), "{err:?}");
    assert!(
        err.to_string().contains("it is a character device"),
        "{err}"
    );
}

#[test]
fn a_library_for_another_machine_is_refused() {
    // e_machine (bytes 18..20, little-endian here): s390x on x86_64 hosts, x86_64 elsewhere.
    let other: u16 = if cfg!(target_arch = "x86_64") { 22 } else { 62 };
    let path = patched_copy(c_plugin(), "other_machine", |b| {
        b[18..20].copy_from_slice(&other.to_le_bytes())
    });
    let err = Plugin::load(&path).unwrap_err();
    assert!(matches!(err, PluginError::NotALibrary { .. }), "{err:?}");
    assert_names_file(&err, &path);
    assert!(
        err.to_string()
            .contains(&format!("(ELF machine {other}), this host is")),
        "{err}"
    );
    assert_host_alive();
}

#[test]
#[cfg(all(target_pointer_width = "64", target_endian = "little"))]
fn a_library_of_another_class_or_byte_order_is_refused() {
    let path = patched_copy(c_plugin(), "class_32", |b| b[4] = 1);
    let err = Plugin::load(&path).unwrap_err();
    assert!(
        err.to_string()
            .contains("a 32-bit ELF file, this host loads 64-bit"),
        "{err}"
    );
    assert_names_file(&err, &path);
    let path = patched_copy(c_plugin(), "big_endian", |b| b[5] = 2);
    let err = Plugin::load(&path).unwrap_err();
    assert!(
        err.to_string()
            .contains("a big-endian ELF file, this host is little-endian"),
        "{err}"
    );
    assert_host_alive();
}

#[test]
fn an_elf_executable_named_so_is_refused() {
    // e_type 2 (ET_EXEC) instead of 3 (ET_DYN).
    let path = patched_copy(c_plugin(), "executable", |b| b[16] = 2);
    let err = Plugin::load(&path).unwrap_err();
    assert!(matches!(err, PluginError::NotALibrary { .. }), "{err:?}");
    assert!(
        err.to_string()
            .contains("an executable (ELF type 2), not a shared library"),
        "{err}"
    );
    assert_host_alive();
}

#[test]
fn discovery_reports_and_skips_bad_files_beside_a_good_plugin() {
    let truncated = truncated_copy(c_plugin(), "disc_truncated", 8000);
    let empty = write(
        &format!("disc_empty.{}", std::env::consts::DLL_EXTENSION),
        b"",
    );
    let text = write(
        &format!("disc_text.{}", std::env::consts::DLL_EXTENSION),
        b"not a library",
    );
    let found = discover(&[
        truncated.clone(),
        empty.clone(),
        text.clone(),
        c_plugin().to_owned(),
    ]);
    // The good plugin is found, each bad file is one problem naming it.
    let plugin = found.find(PluginKind::Backend, "c-joints").unwrap();
    assert_eq!(plugin.info().path, c_plugin());
    for bad in [&truncated, &empty, &text] {
        let named: Vec<_> = found
            .problems
            .iter()
            .filter(|p| p.to_string().contains(&bad.display().to_string()))
            .collect();
        assert_eq!(named.len(), 1, "{}: {:?}", bad.display(), found.problems);
    }
    assert!(found
        .problems
        .iter()
        .any(|p| matches!(p, PluginError::Truncated { path, .. } if path == &truncated)));
}
