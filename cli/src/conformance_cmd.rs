//! `signbot conformance`: the cross-backend suite, each backend in its own child process.

use std::path::{Path, PathBuf};
use std::process::Command;

use signbot_conformance::{
    markdown_table, run_embodiment_cases, run_physics_cases, CaseResult, Check, Report,
};

use crate::{backends, embodiment_cmd};

/// What `conformance` was asked to do.
#[derive(Debug, clap::Args)]
pub(crate) struct ConformanceArgs {
    /// A backend: a built-in name (reference, rapier, mujoco), a plugin's name, or a plugin
    /// library's path; repeatable.
    #[arg(long = "backend", value_name = "BACKEND", required = true)]
    pub(crate) backends: Vec<String>,
    /// Also run the per-robot cases for this embodiment (a name or a manifest); repeatable.
    #[arg(long = "embodiment", value_name = "EMBODIMENT")]
    pub(crate) embodiments: Vec<String>,
    /// Write every backend's report as one JSON document to FILE; `-` prints it on stdout
    /// instead of the text report.
    #[arg(long, value_name = "FILE")]
    pub(crate) json: Option<PathBuf>,
    /// Write a markdown table comparing the backends case by case to FILE.
    #[arg(long, value_name = "FILE")]
    pub(crate) markdown: Option<PathBuf>,
}

/// What the hidden `conformance-worker` (one backend, in a child process) was asked to do.
#[derive(Debug, clap::Args)]
pub(crate) struct WorkerArgs {
    /// The backend to run the suite on.
    #[arg(long)]
    pub(crate) backend: String,
    /// The embodiments whose per-robot cases to run.
    #[arg(long = "embodiment")]
    pub(crate) embodiments: Vec<String>,
}

/// Runs the suite for one backend in this process and prints its report as JSON (the child side).
pub(crate) fn worker(args: &WorkerArgs, plugins: &[PathBuf]) -> Result<(), String> {
    let b = backends::resolve(&args.backend, plugins)?;
    let mut cases = run_physics_cases(b.as_ref());
    for e in &args.embodiments {
        let spec = embodiment_cmd::load(plugins, e)?;
        cases.extend(run_embodiment_cases(b.as_ref(), &spec));
    }
    let report = Report {
        backend: b.name().to_owned(),
        cases,
    };
    stdoutln!(
        "{}",
        serde_json::to_string(&report).map_err(|e| e.to_string())?
    );
    Ok(())
}

/// A report for a backend whose process did not produce one.
fn died(backend: &str, why: String) -> Report {
    Report {
        backend: backend.to_owned(),
        cases: vec![CaseResult {
            name: "backend_process".into(),
            description: "The backend's process ran the suite to the end.".into(),
            unit: "-".into(),
            check: Check::Within {
                reference: 1.0,
                tolerance: 0.0,
            },
            measured: None,
            passed: false,
            error: Some(why),
        }],
    }
}

fn run_child(backend: &str, embodiments: &[String], plugins: &[PathBuf]) -> Report {
    let exe = match std::env::current_exe() {
        Ok(e) => e,
        Err(e) => return died(backend, format!("cannot find the signbot executable: {e}")),
    };
    let mut cmd = Command::new(exe);
    for p in plugins {
        cmd.arg("--plugin").arg(p);
    }
    cmd.args(["conformance-worker", "--backend", backend]);
    for e in embodiments {
        cmd.args(["--embodiment", e]);
    }
    let output = match cmd.output() {
        Ok(o) => o,
        Err(e) => return died(backend, format!("cannot start the backend's process: {e}")),
    };
    let stderr = String::from_utf8_lossy(&output.stderr);
    if !output.status.success() {
        let how = match output.status.code() {
            Some(code) => format!("exit code {code}"),
            None => "killed by a signal (the backend aborted)".to_owned(),
        };
        let tail: String = stderr.lines().rev().take(3).collect::<Vec<_>>().join(" / ");
        return died(
            backend,
            format!("the backend's process ended with {how}: {tail}"),
        );
    }
    let stdout = String::from_utf8_lossy(&output.stdout);
    match stdout.lines().last().map(serde_json::from_str::<Report>) {
        Some(Ok(report)) => report,
        _ => died(backend, "the backend's process printed no report".into()),
    }
}

fn print_report(report: &Report) {
    stdoutln!("backend {}", report.backend);
    for c in &report.cases {
        let measured = match (c.measured, &c.error) {
            (Some(m), _) => signbot_conformance::fmt_num(m),
            (None, Some(e)) => format!("error: {e}"),
            (None, None) => "-".into(),
        };
        stdoutln!(
            "  {} {:<44} {:>14} {:<5} (reference {})",
            if c.passed { "pass" } else { "FAIL" },
            c.name,
            measured,
            c.unit,
            c.check.describe()
        );
    }
    let failed = report.cases.iter().filter(|c| !c.passed).count();
    stdoutln!(
        "  {} of {} cases passed\n",
        report.cases.len() - failed,
        report.cases.len()
    );
}

pub(crate) fn run(args: &ConformanceArgs, plugins: &[PathBuf]) -> Result<(), String> {
    let (backends, embodiments) = (&args.backends, &args.embodiments);
    let (json, markdown) = (args.json.as_deref(), args.markdown.as_deref());
    // `--json -`: the JSON document is the only thing on stdout.
    let json_to_stdout = json.is_some_and(|p| p == Path::new("-"));
    let bar = crate::progress_bar(
        backends.len() as u64,
        "{elapsed_precise} [{bar:30}] {pos}/{len} backends  {msg}",
        json_to_stdout,
    );
    bar.enable_steady_tick(std::time::Duration::from_millis(250));
    let reports: Vec<Report> = backends
        .iter()
        .map(|b| {
            bar.set_message(format!("running the suite on {b}"));
            let report = run_child(b, embodiments, plugins);
            bar.inc(1);
            report
        })
        .collect();
    bar.finish_and_clear();
    if !json_to_stdout {
        for r in &reports {
            print_report(r);
        }
    }
    if let Some(path) = json {
        let text = serde_json::to_string_pretty(&reports).map_err(|e| e.to_string())?;
        if json_to_stdout {
            stdoutln!("{text}");
        } else {
            crate::files::write_atomically(path, &text)?;
        }
    }
    if let Some(path) = markdown {
        crate::files::write_atomically(path, &markdown_table(&reports))?;
    }
    let failed: Vec<&str> = reports
        .iter()
        .filter(|r| !r.passed())
        .map(|r| r.backend.as_str())
        .collect();
    if failed.is_empty() {
        Ok(())
    } else {
        Err(format!("conformance failed for: {}", failed.join(", ")))
    }
}
