//! What the command tests share.

use std::process::{Command, Output};

/// Runs the built `signbot` binary from the workspace root.
pub(crate) fn signbot(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_signbot"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .output()
        .expect("the signbot binary runs")
}

/// The data an `episode.html` embeds (its `episode-data` JSON).
#[allow(dead_code)]
pub(crate) fn page_data(page: &std::path::Path) -> serde_json::Value {
    let html = std::fs::read_to_string(page).expect("the page is there");
    let start = html
        .find("id=\"episode-data\">")
        .expect("the page has its data")
        + "id=\"episode-data\">".len();
    let end = start + html[start..].find("</script>").expect("the data ends");
    serde_json::from_str(&html[start..end]).expect("the data is JSON")
}
