//! `--json` on the commands that gained it: one JSON document on stdout, nothing else there.

mod common;
use common::signbot;

fn json_of(out: &std::process::Output) -> serde_json::Value {
    serde_json::from_slice(&out.stdout).unwrap_or_else(|e| {
        panic!(
            "stdout is not one JSON document ({e}):\n{}\nstderr: {}",
            String::from_utf8_lossy(&out.stdout),
            String::from_utf8_lossy(&out.stderr)
        )
    })
}

#[test]
fn embodiment_new_reports_the_manifest_as_json() {
    let dir = std::env::temp_dir().join(format!("signbot-new-json-{}", std::process::id()));
    std::fs::remove_dir_all(&dir).ok();
    let urdf = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../sdk/core/tests/fixtures/urdf/humanoid55_floating.urdf"
    );
    let out = signbot(&[
        "embodiment",
        "new",
        "--urdf",
        urdf,
        "--out",
        dir.to_str().unwrap(),
        "--name",
        "my_robot",
        "--json",
    ]);
    let manifest = dir.join("my_robot.toml");
    let written = manifest.is_file();
    std::fs::remove_dir_all(&dir).ok();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(written);
    let report = json_of(&out);
    assert_eq!(report["name"], "my_robot");
    assert_eq!(report["manifest"], manifest.display().to_string());
    assert_eq!(report["floating_base"], true);
    assert!(report["dof"].as_u64().unwrap() > 0);
    // Everything of this humanoid is inferred (issue 20): no TODO left, the guesses counted.
    assert_eq!(report["todos"], 0);
    assert!(report["guesses"].as_u64().unwrap() > 0);
    assert!(report["next"]
        .as_str()
        .unwrap()
        .contains("signbot embodiment check"));
}

#[test]
fn conformance_json_dash_prints_the_reports_on_stdout() {
    let out = signbot(&["conformance", "--backend", "reference", "--json", "-"]);
    let reports = json_of(&out);
    let reports = reports.as_array().expect("an array of reports");
    assert_eq!(reports.len(), 1);
    assert_eq!(reports[0]["backend"], "reference");
    let cases = reports[0]["cases"].as_array().unwrap();
    assert!(!cases.is_empty());
    let all_passed = cases.iter().all(|c| c["passed"] == true);
    assert_eq!(out.status.success(), all_passed);
    // No text report mixed in, and no file named "-".
    assert!(!String::from_utf8_lossy(&out.stdout).contains("cases passed"));
    assert!(!std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../-")).exists());
}
