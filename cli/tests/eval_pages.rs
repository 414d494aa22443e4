//! `signbot eval --pages` writes each episode's 3-D page beside the table (issue 23).

mod common;
use common::signbot;

#[test]
fn eval_pages_writes_one_page_per_episode() {
    let out = std::env::temp_dir().join(format!("signbot-eval-pages-{}", std::process::id()));
    let run = signbot(&[
        "eval",
        "--embodiment",
        "h1",
        "--backend",
        "rapier",
        "--sentences",
        "1",
        "--seed",
        "7",
        "--pages",
        "--json",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let mut pages: Vec<String> = std::fs::read_dir(out.join("episodes"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    pages.sort();
    // One episode per method of the table, on the one backend, sentence and seed.
    assert_eq!(
        pages,
        [
            "rapier_ankle_balance_0_7.html",
            "rapier_pd_stand_0_7.html",
            "rapier_signbot_0_7.html",
            "rapier_whole_body_0_7.html"
        ]
    );
    let data = common::page_data(&out.join("episodes/rapier_signbot_0_7.html"));
    assert_eq!(data["name"], "h1");
    assert!(!data["links"].as_array().unwrap().is_empty());
    std::fs::remove_dir_all(&out).unwrap();
}
