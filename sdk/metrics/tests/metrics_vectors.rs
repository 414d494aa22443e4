//! Every golden value of `fixtures/metrics/metric_vectors.json` (produced with sacrebleu 2.6.0,
//! rouge-score 0.1.2, PyPI `rouge` 1.0.1 and numpy; copied unchanged from the research vectors)
//! against `signbot_metrics`. Tolerances are the vectors' own: 1e-9 relative for text metrics,
//! 1e-9 absolute for geometry. Every key of the file is dispatched explicitly: a key this test does
//! not know fails it, so no vector is skipped silently.

use nalgebra::Vector3;
use serde_json::{Map, Value};

use signbot_metrics::motion::{
    dtw_jpe, dtw_pa_jpe, frame_error, umeyama, Alignment, Dtw, KeypointSeq,
};
use signbot_metrics::text::{
    bleu, rouge_l, sacrebleu_bleu, BleuConvention, BleuScore, BleuStats, BleuTokenizer,
    RougeConvention, Smoothing,
};

const VECTORS: &str = include_str!("fixtures/metrics/metric_vectors.json");

fn vectors() -> Map<String, Value> {
    serde_json::from_str(VECTORS).expect("the vectors parse")
}

/// Collects mismatches so that one run reports all of them, and counts the values checked.
#[derive(Debug, Default)]
struct Checker {
    failures: Vec<String>,
    checked: usize,
}

impl Checker {
    fn rel(&mut self, what: &str, actual: f64, expected: &Value) {
        let e = expected
            .as_f64()
            .unwrap_or_else(|| panic!("{what}: not a number"));
        self.checked += 1;
        // NaN fails too.
        let ok = (actual - e).abs() <= 1e-9 * e.abs();
        if !ok {
            self.failures
                .push(format!("{what}: got {actual:.17}, expected {e:.17}"));
        }
    }

    fn abs(&mut self, what: &str, actual: f64, expected: &Value) {
        let e = expected
            .as_f64()
            .unwrap_or_else(|| panic!("{what}: not a number"));
        self.checked += 1;
        let ok = (actual - e).abs() <= 1e-9;
        if !ok {
            self.failures
                .push(format!("{what}: got {actual:.17}, expected {e:.17}"));
        }
    }

    fn int(&mut self, what: &str, actual: u64, expected: &Value) {
        let e = expected
            .as_u64()
            .unwrap_or_else(|| panic!("{what}: not an integer"));
        self.checked += 1;
        if actual != e {
            self.failures
                .push(format!("{what}: got {actual}, expected {e}"));
        }
    }

    fn rel_list(&mut self, what: &str, actual: &[f64], expected: &Value) {
        let e = expected.as_array().expect("a list");
        assert_eq!(actual.len(), e.len(), "{what}: length");
        for (k, (a, e)) in actual.iter().zip(e).enumerate() {
            self.rel(&format!("{what}[{k}]"), *a, e);
        }
    }

    fn int_list(&mut self, what: &str, actual: &[u64], expected: &Value) {
        let e = expected.as_array().expect("a list");
        assert_eq!(actual.len(), e.len(), "{what}: length");
        for (k, (a, e)) in actual.iter().zip(e).enumerate() {
            self.int(&format!("{what}[{k}]"), *a, e);
        }
    }

    fn finish(self, name: &str) -> usize {
        assert!(
            self.failures.is_empty(),
            "{name}: {} of {} values differ:\n{}",
            self.failures.len(),
            self.checked,
            self.failures.join("\n")
        );
        self.checked
    }
}

fn strings(v: &Value) -> Vec<String> {
    v.as_array()
        .expect("a list of strings")
        .iter()
        .map(|s| s.as_str().expect("a string").to_owned())
        .collect()
}

/// The `signjoey` / `slrt_unisign_bleu` blocks: `bleu1..4`, `precisions`, `bp`, `sys_len`,
/// `ref_len`, `correct`, `total`.
fn check_bleu_block(c: &mut Checker, what: &str, score: &BleuScore, block: &Value) {
    for (key, v) in block.as_object().expect("an object") {
        let w = format!("{what}.{key}");
        match key.as_str() {
            "bleu1" => c.rel(&w, score.bleu[0], v),
            "bleu2" => c.rel(&w, score.bleu[1], v),
            "bleu3" => c.rel(&w, score.bleu[2], v),
            "bleu4" => c.rel(&w, score.bleu[3], v),
            "precisions" => c.rel_list(&w, &score.precisions, v),
            "bp" => c.rel(&w, score.bp, v),
            "sys_len" => c.int(&w, score.stats.sys_len, v),
            "ref_len" => c.int(&w, score.stats.ref_len, v),
            "correct" | "counts" => c.int_list(&w, &score.stats.correct, v),
            "total" | "totals" => c.int_list(&w, &score.stats.total, v),
            "score" => c.rel(&w, score.bleu[3], v),
            "signature" => {
                c.checked += 1;
                if Some(score.signature()) != v.as_str() {
                    c.failures
                        .push(format!("{w}: got {:?}, expected {v}", score.signature()));
                }
            }
            other => panic!("{what}: unknown key `{other}`"),
        }
    }
}

#[test]
fn every_text_vector_matches() {
    let all = vectors();
    let cases = all["text_cases"].as_object().expect("text_cases");
    assert_eq!(cases.len(), 9, "the nine documented cases");
    let mut c = Checker::default();
    for (name, case) in cases {
        let case = case.as_object().expect("a case");
        let hyp = strings(&case["hyp"]);
        let reference = strings(&case["ref"]);
        let sacre = bleu(&hyp, &reference, BleuConvention::Sacrebleu).unwrap();
        let none_stats = BleuStats::from_corpus(&hyp, &reference, BleuTokenizer::None).unwrap();
        for (key, v) in case {
            let what = format!("{name}.{key}");
            let rouge = |conv| rouge_l(&hyp, &reference, conv).unwrap();
            match key.as_str() {
                "hyp" | "ref" => {}
                "sacrebleu_default" => check_bleu_block(&mut c, &what, &sacre, v),
                "signjoey" => {
                    let s = bleu(&hyp, &reference, BleuConvention::Signjoey).unwrap();
                    check_bleu_block(&mut c, &what, &s, v);
                }
                "slrt_unisign_bleu" => {
                    let s = bleu(&hyp, &reference, BleuConvention::Slrt).unwrap();
                    check_bleu_block(&mut c, &what, &s, v);
                }
                "sacrebleu_default_tok_zh" => {
                    let s = bleu(&hyp, &reference, BleuConvention::SacrebleuZh).unwrap();
                    c.rel(&what, s.bleu[3], v);
                }
                "pltrdy_rouge_pkg_rougeL_f" => c.rel(&what, rouge(RougeConvention::Pltrdy).f, v),
                "rouge_score_pkg_rougeL_f" => c.rel(&what, rouge(RougeConvention::RougeScore).f, v),
                "rouge_score_pkg_rougeL_p" => c.rel(&what, rouge(RougeConvention::RougeScore).p, v),
                "rouge_score_pkg_rougeL_r" => c.rel(&what, rouge(RougeConvention::RougeScore).r, v),
                "rougeL_f1_whitespace" => c.rel(&what, rouge(RougeConvention::F1Whitespace).f, v),
                "rougeL_tf_seq2seq_beta_P_over_R" => {
                    c.rel(&what, rouge(RougeConvention::TfSeq2seq).f, v)
                }
                "rougeL_coco_beta_1_2" => c.rel(&what, rouge(RougeConvention::Coco).f, v),
                k => {
                    // sacrebleu_bleu{n}_none_floor0 and sacrebleu_bleu{n}_13a_exp.
                    let rest = k
                        .strip_prefix("sacrebleu_bleu")
                        .unwrap_or_else(|| panic!("{name}: unknown key `{k}`"));
                    let n: usize = rest[..1].parse().expect("an order");
                    match &rest[1..] {
                        "_none_floor0" => {
                            let s = sacrebleu_bleu(&none_stats, n, Smoothing::Floor(0.0), true);
                            c.rel(&what, s.score, v);
                        }
                        "_13a_exp" => c.rel(&what, sacre.bleu[n - 1], v),
                        _ => panic!("{name}: unknown key `{k}`"),
                    }
                }
            }
        }
    }
    let n = c.finish("text vectors");
    eprintln!("{n} text values match");
    assert!(n > 300, "only {n} values checked");
}

fn seq(v: &Value) -> KeypointSeq {
    let frames: Vec<Vec<[f64; 3]>> = v
        .as_array()
        .expect("frames")
        .iter()
        .map(|f| {
            f.as_array()
                .expect("joints")
                .iter()
                .map(|p| {
                    let p = p.as_array().expect("xyz");
                    [0, 1, 2].map(|k| p[k].as_f64().expect("a number"))
                })
                .collect()
        })
        .collect();
    KeypointSeq::from_frames(&frames).unwrap()
}

fn check_dtw(c: &mut Checker, what: &str, d: &Dtw, cost_00: f64, block: &Value) {
    for (key, v) in block.as_object().expect("an object") {
        let w = format!("{what}.{key}");
        match key.as_str() {
            "accumulated_cost" => c.abs(&w, d.accumulated_cost, v),
            "path_len" => c.int(&w, d.path_len() as u64, v),
            "mean_over_path" => c.abs(&w, d.mean_over_path(), v),
            "per_ref_frame" => c.abs(&w, d.per_ref_frame(), v),
            "per_pred_frame" => c.abs(&w, d.per_pred_frame(), v),
            "cost_matrix_00" => c.abs(&w, cost_00, v),
            other => panic!("{what}: unknown key `{other}`"),
        }
    }
}

#[test]
fn every_geometry_vector_matches() {
    let all = vectors();
    let g = all["geometry"].as_object().expect("geometry");
    let pred = seq(&g["pred_seq"]);
    let reference = seq(&g["ref_seq"]);
    assert_eq!(
        (pred.frames(), reference.frames(), pred.joints()),
        (8, 6, 5)
    );
    let mut c = Checker::default();
    let x0 = pred.frame(0);
    let y0 = reference.frame(0);
    for (key, v) in g {
        match key.as_str() {
            "pred_seq" | "ref_seq" | "notes" => {}
            "procrustes_single_frame" => {
                for (k, v) in v.as_object().expect("an object") {
                    let w = format!("procrustes_single_frame.{k}");
                    match k.as_str() {
                        // The inputs are the sequences' first frames.
                        "x" => assert_eq!(seq(&Value::Array(vec![v.clone()])).frame(0), x0),
                        "y" => assert_eq!(seq(&Value::Array(vec![v.clone()])).frame(0), y0),
                        "aligned_x" => {
                            let s = umeyama(x0, y0).unwrap();
                            let expected = seq(&Value::Array(vec![v.clone()]));
                            for (j, (p, e)) in x0.iter().zip(expected.frame(0)).enumerate() {
                                let a: Vector3<f64> = s.apply(p);
                                for k in 0..3 {
                                    c.abs(&format!("{w}[{j}][{k}]"), a[k], &Value::from(e[k]));
                                }
                            }
                        }
                        "mpjpe_after_PA" => c.abs(
                            &w,
                            frame_error(x0, y0, Alignment::Procrustes, None).unwrap(),
                            v,
                        ),
                        "mpjpe_after_root_translate" => c.abs(
                            &w,
                            frame_error(x0, y0, Alignment::Translation { joint: 0 }, None).unwrap(),
                            v,
                        ),
                        "mpjpe_raw" => {
                            c.abs(&w, frame_error(x0, y0, Alignment::None, None).unwrap(), v)
                        }
                        other => panic!("procrustes_single_frame: unknown key `{other}`"),
                    }
                }
            }
            "dtw_procrustes" => {
                let d = dtw_pa_jpe(&pred, &reference, None).unwrap();
                let c00 = frame_error(x0, y0, Alignment::Procrustes, None).unwrap();
                check_dtw(&mut c, key, &d, c00, v);
            }
            "dtw_translate" => {
                let d = dtw_jpe(&pred, &reference, 0, None).unwrap();
                let c00 = frame_error(x0, y0, Alignment::Translation { joint: 0 }, None).unwrap();
                check_dtw(&mut c, key, &d, c00, v);
            }
            other => panic!("geometry: unknown key `{other}`"),
        }
    }
    let n = c.finish("geometry vectors");
    eprintln!("{n} geometry values match");
    assert_eq!(
        n,
        15 + 3 + 12,
        "aligned_x (15), 3 single-frame errors, 2 × 6 DTW values"
    );
}

#[test]
fn fixture_is_the_unchanged_research_file() {
    // The README of the research vectors gives the file's sha256; the fixture must stay a verbatim
    // copy (numbers unchanged). Checked on its size and a few anchors (no hashing crate here).
    assert_eq!(VECTORS.len(), 28439);
    assert!(VECTORS.contains("\"accumulated_cost\": 0.008536628636689017"));
    assert!(VECTORS.contains("\"sacrebleu_default_tok_zh\": 67.31821382417488"));
}

// ---------------------------------------------------------------------------------------------
// Extra cases: tokenizer and ROUGE edge cases, values from sacrebleu 2.6.0 and rouge-score 0.1.2
// (fixtures/metrics/text_extra.json, written and checked by scripts/golden/metrics_text_golden.py).

const EXTRA: &str = include_str!("fixtures/metrics/text_extra.json");

/// A `bleu_*` block: `scores` (BLEU-1..4), and for n = 4 `precisions`, `bp`, `counts`, `totals`,
/// `sys_len`, `ref_len`, `signature`.
fn check_sacrebleu_block(
    c: &mut Checker,
    what: &str,
    scores: [f64; 4],
    b4: &signbot_metrics::text::Bleu26,
    stats: &BleuStats,
    signature: Option<&str>,
    block: &Value,
) {
    for (key, v) in block.as_object().expect("an object") {
        let w = format!("{what}.{key}");
        match key.as_str() {
            "scores" => c.rel_list(&w, &scores, v),
            "precisions" => c.rel_list(&w, &b4.precisions, v),
            "bp" => c.rel(&w, b4.bp, v),
            "counts" => c.int_list(&w, &stats.correct, v),
            "totals" => c.int_list(&w, &stats.total, v),
            "sys_len" => c.int(&w, stats.sys_len, v),
            "ref_len" => c.int(&w, stats.ref_len, v),
            "signature" => {
                if let Some(s) = signature {
                    c.checked += 1;
                    if Some(s) != v.as_str() {
                        c.failures.push(format!("{w}: got {s:?}, expected {v}"));
                    }
                }
            }
            other => panic!("{what}: unknown key `{other}`"),
        }
    }
}

#[test]
fn every_extra_text_case_matches_sacrebleu_and_rouge_score() {
    use signbot_metrics::text::{tokenize_13a, tokenize_zh};
    let all: Map<String, Value> = serde_json::from_str(EXTRA).expect("the extra cases parse");
    let cases = all["cases"].as_object().expect("cases");
    assert!(cases.len() >= 14);
    let mut c = Checker::default();
    for (name, case) in cases {
        let case = case.as_object().expect("a case");
        let hyp = strings(&case["hyp"]);
        let reference = strings(&case["ref"]);
        for (key, v) in case {
            let what = format!("{name}.{key}");
            match key.as_str() {
                "hyp" | "ref" => {}
                "tok_13a" | "tok_zh" => {
                    let tok = if key == "tok_13a" {
                        tokenize_13a
                    } else {
                        tokenize_zh
                    };
                    for (side, lines) in [("hyp", &hyp), ("ref", &reference)] {
                        for (i, (line, expected)) in lines.iter().zip(strings(&v[side])).enumerate()
                        {
                            c.checked += 1;
                            let got = tok(line.trim_end());
                            if got != expected {
                                c.failures.push(format!(
                                    "{what}.{side}[{i}]: got {got:?}, expected {expected:?}"
                                ));
                            }
                        }
                    }
                }
                "bleu_13a_exp" | "bleu_zh_exp" => {
                    let conv = if key == "bleu_13a_exp" {
                        BleuConvention::Sacrebleu
                    } else {
                        BleuConvention::SacrebleuZh
                    };
                    let s = bleu(&hyp, &reference, conv).unwrap();
                    let b4 = sacrebleu_bleu(&s.stats, 4, Smoothing::Exp, false);
                    assert_eq!(b4.precisions, s.precisions);
                    check_sacrebleu_block(
                        &mut c,
                        &what,
                        s.bleu,
                        &b4,
                        &s.stats,
                        Some(conv.signature()),
                        v,
                    );
                }
                "bleu_none_floor0_eff" => {
                    let stats =
                        BleuStats::from_corpus(&hyp, &reference, BleuTokenizer::None).unwrap();
                    let scores = [1, 2, 3, 4]
                        .map(|n| sacrebleu_bleu(&stats, n, Smoothing::Floor(0.0), true).score);
                    let b4 = sacrebleu_bleu(&stats, 4, Smoothing::Floor(0.0), true);
                    // No signbot convention prints this signature (it is the 2.6 cross-check of
                    // signjoey's BLEU), so it is not compared.
                    check_sacrebleu_block(&mut c, &what, scores, &b4, &stats, None, v);
                }
                "rouge_score_rougeL" => {
                    let r = rouge_l(&hyp, &reference, RougeConvention::RougeScore).unwrap();
                    c.rel(&format!("{what}.f"), r.f, &v["f"]);
                    c.rel(&format!("{what}.p"), r.p, &v["p"]);
                    c.rel(&format!("{what}.r"), r.r, &v["r"]);
                }
                other => panic!("{name}: unknown key `{other}`"),
            }
        }
    }
    let n = c.finish("extra text cases");
    eprintln!("{n} extra text values match");
}
