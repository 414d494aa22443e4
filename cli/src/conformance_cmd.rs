//! `signbot conformance`: the cross-backend suite, each backend in its own child process.

use std::path::{Path, PathBuf};
use std::process::Command;

use signbot_conformance::{
    markdown_table, run_embodiment_cases, run_physics_cases, CaseResult, Check, Report,
};

use crate::{backends, builtin, embodiment_cmd};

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

/// The name and meaning of signal `signal` in this platform's numbering, if it is a common one.
#[cfg(unix)]
fn signal_name(signal: i32) -> Option<(&'static str, &'static str)> {
    // The numbers POSIX systems share; SIGBUS, SIGUSR1, SIGUSR2 and SIGSYS differ between Linux
    // and the BSDs (macOS).
    let common = match signal {
        1 => Some(("SIGHUP", "hang-up")),
        2 => Some(("SIGINT", "interrupted")),
        3 => Some(("SIGQUIT", "quit")),
        4 => Some(("SIGILL", "illegal instruction")),
        5 => Some(("SIGTRAP", "trace trap")),
        6 => Some(("SIGABRT", "aborted")),
        8 => Some(("SIGFPE", "arithmetic exception")),
        9 => Some(("SIGKILL", "killed, e.g. by the out-of-memory killer")),
        11 => Some(("SIGSEGV", "segmentation fault: an invalid memory access")),
        13 => Some(("SIGPIPE", "broken pipe")),
        14 => Some(("SIGALRM", "alarm clock")),
        15 => Some(("SIGTERM", "terminated")),
        24 => Some(("SIGXCPU", "CPU time limit exceeded")),
        25 => Some(("SIGXFSZ", "file size limit exceeded")),
        _ => None,
    };
    const BUS: (&str, &str) = (
        "SIGBUS",
        "bus error: a mapped page without backing, e.g. of a truncated library",
    );
    common.or(if cfg!(any(target_os = "linux", target_os = "android")) {
        match signal {
            7 => Some(BUS),
            10 => Some(("SIGUSR1", "user signal 1")),
            12 => Some(("SIGUSR2", "user signal 2")),
            31 => Some(("SIGSYS", "bad system call")),
            _ => None,
        }
    } else {
        match signal {
            10 => Some(BUS),
            12 => Some(("SIGSYS", "bad system call")),
            30 => Some(("SIGUSR1", "user signal 1")),
            31 => Some(("SIGUSR2", "user signal 2")),
            _ => None,
        }
    })
}

/// How a child process that did not succeed ended: its exit code, or the signal that killed it.
fn how_it_ended(status: std::process::ExitStatus) -> String {
    if let Some(code) = status.code() {
        return format!("exit code {code}");
    }
    #[cfg(unix)]
    {
        use std::os::unix::process::ExitStatusExt;
        if let Some(signal) = status.signal() {
            let core = if status.core_dumped() {
                ", core dumped"
            } else {
                ""
            };
            return match signal_name(signal) {
                Some((name, meaning)) => format!("signal {signal} ({name}, {meaning}{core})"),
                None => format!("signal {signal} (unnamed here{core})"),
            };
        }
    }
    format!("{status} (no exit code)")
}

/// Loads every `--embodiment` once here, before any backend runs: an unknown name or a bad
/// manifest is the command's error, not a failure of every backend's process.
fn check_embodiments(embodiments: &[String], plugins: &[PathBuf]) -> Result<(), String> {
    for target in embodiments {
        if let Err(e) = embodiment_cmd::load(plugins, target) {
            let path = Path::new(target);
            if path.exists() || target.ends_with(".toml") || builtin::find(target).is_some() {
                return Err(format!("--embodiment {target}: {e}"));
            }
            let mut known: Vec<String> = builtin::ALL.iter().map(|b| b.name.to_owned()).collect();
            for plugin in &crate::plugins_cmd::discover_warning(plugins).plugins {
                if plugin.info().kind != signbot::plugin::PluginKind::Embodiment {
                    continue;
                }
                for spec in plugin.embodiments().unwrap_or_default() {
                    if !known.iter().any(|k| k == spec.name()) {
                        known.push(spec.name().to_owned());
                    }
                }
            }
            return Err(format!(
                "unknown embodiment '{target}' (known: {}; or give a manifest file)",
                known.join(", ")
            ));
        }
    }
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
        let how = how_it_ended(output.status);
        // Its last three lines of stderr, in order.
        let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
        let tail = lines[lines.len().saturating_sub(3)..].join(" / ");
        let why = if tail.is_empty() {
            format!("the backend's process ended with {how} and printed nothing on stderr")
        } else {
            format!("the backend's process ended with {how}: {tail}")
        };
        return died(backend, why);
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

/// Checks `--json FILE` and `--markdown FILE` before the suite runs: a bad one fails now, not
/// after every backend's cases; neither may be an input (a manifest, a plugin) or the other.
fn check_outputs(args: &ConformanceArgs, plugins: &[PathBuf]) -> Result<(), String> {
    let mut inputs: Vec<&Path> = args.backends.iter().map(Path::new).collect();
    inputs.extend(args.embodiments.iter().map(Path::new));
    inputs.extend(plugins.iter().map(PathBuf::as_path));
    let mut outputs = Vec::new();
    if let Some(path) = args.json.as_deref().filter(|p| *p != Path::new("-")) {
        crate::files::check_output_file("--json", path, &inputs)?;
        outputs.push(path);
    }
    if let Some(path) = args.markdown.as_deref() {
        crate::files::check_output_file("--markdown", path, &inputs)?;
        outputs.push(path);
    }
    signbot::fs::check_distinct_outputs(&outputs).map_err(|e| e.to_string())
}

pub(crate) fn run(args: &ConformanceArgs, plugins: &[PathBuf]) -> Result<(), String> {
    check_outputs(args, plugins)?;
    let (backends, embodiments) = (&args.backends, &args.embodiments);
    let (json, markdown) = (args.json.as_deref(), args.markdown.as_deref());
    // `--json -`: the JSON document is the only thing on stdout.
    let json_to_stdout = json.is_some_and(|p| p == Path::new("-"));
    check_embodiments(embodiments, plugins)?;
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
