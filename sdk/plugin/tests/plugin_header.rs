//! The committed C header `sdk/plugin/include/signbot_plugin.h` is what cbindgen makes of
//! `sdk/plugin/src/abi.rs` with `sdk/plugin/cbindgen.toml`.
//!
//! After changing the ABI, rewrite the header with
//!
//! ```text
//! SIGNBOT_UPDATE_HEADER=1 cargo test -p signbot-plugin --test plugin_header
//! ```
//!
//! and commit it with the change.

use std::path::{Path, PathBuf};

use signbot_plugin::abi::{ENTRY_SYMBOL, SB_MAGIC};

const UPDATE_ENV: &str = "SIGNBOT_UPDATE_HEADER";

fn sdk_dir() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn header_path() -> PathBuf {
    sdk_dir().join("include").join("signbot_plugin.h")
}

fn abi_path() -> PathBuf {
    sdk_dir().join("src").join("abi.rs")
}

/// The header as cbindgen generates it now.
fn generate() -> String {
    let config = cbindgen::Config::from_file(sdk_dir().join("cbindgen.toml"))
        .unwrap_or_else(|e| panic!("sdk/plugin/cbindgen.toml: {e}"));
    let bindings = cbindgen::Builder::new()
        .with_config(config)
        .with_src(abi_path())
        .generate()
        .unwrap_or_else(|e| panic!("cbindgen cannot generate the header from abi.rs: {e}"));
    let mut out = Vec::new();
    bindings.write(&mut out);
    String::from_utf8(out).expect("cbindgen writes UTF-8")
}

#[test]
fn committed_header_matches_abi_rs() {
    let generated = generate();
    let path = header_path();
    if std::env::var_os(UPDATE_ENV).is_some_and(|v| v == "1") {
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(&path, &generated).unwrap();
        eprintln!("wrote {}", path.display());
        return;
    }
    let committed = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!(
            "{}: {e}; generate it with `{UPDATE_ENV}=1 cargo test -p signbot-plugin --test plugin_header`",
            path.display()
        )
    });
    if committed != generated {
        let first = committed
            .lines()
            .zip(generated.lines())
            .position(|(a, b)| a != b)
            .unwrap_or_else(|| committed.lines().count().min(generated.lines().count()));
        panic!(
            "{} is out of date with sdk/plugin/src/abi.rs (first difference at line {}:\n  \
             committed: {:?}\n  generated: {:?});\nregenerate it with \
             `{UPDATE_ENV}=1 cargo test -p signbot-plugin --test plugin_header` and commit it",
            path.display(),
            first + 1,
            committed.lines().nth(first).unwrap_or("<end of file>"),
            generated.lines().nth(first).unwrap_or("<end of file>"),
        );
    }
}

/// Every public type of abi.rs is in the header (cbindgen only emits the types listed in
/// `[export] include`, since abi.rs has no functions that would pull them in).
#[test]
fn header_has_every_abi_type_and_constant() {
    let abi = std::fs::read_to_string(abi_path()).unwrap();
    let header = generate();
    let mut missing = Vec::new();
    for line in abi.lines() {
        let line = line.trim_start();
        let name_after = |prefix: &str| {
            line.strip_prefix(prefix).map(|rest| {
                rest.split(|c: char| !(c.is_alphanumeric() || c == '_'))
                    .next()
                    .unwrap()
                    .to_owned()
            })
        };
        if let Some(name) = name_after("pub struct ").or_else(|| name_after("pub type ")) {
            // `typedef struct X {...} X;`, `typedef int32_t X;` or `typedef ... (*X)(...);`
            if !header.contains(&format!(" {name};")) && !header.contains(&format!("(*{name})(")) {
                missing.push(name);
            }
        } else if line.starts_with("pub const fn ") {
            continue;
        } else if let Some(name) = name_after("pub const ") {
            // ENTRY_SYMBOL is the one constant written by hand (as SIGNBOT_PLUGIN_ENTRY).
            if name != "ENTRY_SYMBOL" && !header.contains(&format!("#define {name} ")) {
                missing.push(name);
            }
        }
    }
    assert!(
        missing.is_empty(),
        "abi.rs items missing from the header (add the types to [export] include in \
         sdk/plugin/cbindgen.toml): {missing:?}"
    );
}

/// The two values the header states differently from abi.rs.
#[test]
fn hand_written_values_agree_with_abi_rs() {
    assert_eq!(SB_MAGIC, u64::from_be_bytes(*b"SIGNBOT1"));
    let header = generate();
    let symbol = std::str::from_utf8(ENTRY_SYMBOL.strip_suffix(b"\0").unwrap()).unwrap();
    let define = format!("#define SIGNBOT_PLUGIN_ENTRY \"{symbol}\"");
    assert!(header.contains(&define), "the header lacks `{define}`");
    assert!(
        header.contains(&format!("const struct SbDescriptor *{symbol}(void);")),
        "the header does not declare the entry function"
    );
}
