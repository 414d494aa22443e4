//! The cross-backend conformance suite.
//!
//! Physical cases, each with a reference value (analytic, or the SDK's own dynamics integrated by
//! the reference backend), a tolerance, the value the backend produced and a verdict. Run it
//! against any [`PhysicsBackend`] — a built-in, or a third-party plugin loaded from its shared
//! library — with [`run_physics_cases`] and, per robot, [`run_embodiment_cases`]. The `signbot
//! conformance` command runs every backend in its own child process, so a backend that aborts
//! fails its cases instead of the suite.

#![warn(missing_docs)]

mod cases;
mod embodiment_cases;
mod models;

use serde::{Deserialize, Serialize};
use signbot::embodiment::EmbodimentSpec;
use signbot::sim::{PhysicsBackend, SimError};

use cases::PHYSICS_CASES;

/// How a measured value is judged.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Check {
    /// |measured − reference| ≤ tolerance.
    Within {
        /// The reference value.
        reference: f64,
        /// The tolerance.
        tolerance: f64,
    },
    /// measured ≤ limit.
    AtMost {
        /// The limit.
        limit: f64,
    },
    /// measured ≥ limit.
    AtLeast {
        /// The limit.
        limit: f64,
    },
}

impl Check {
    /// Whether `measured` passes.
    pub fn passes(&self, measured: f64) -> bool {
        if !measured.is_finite() {
            return false;
        }
        match *self {
            Check::Within {
                reference,
                tolerance,
            } => (measured - reference).abs() <= tolerance,
            Check::AtMost { limit } => measured <= limit,
            Check::AtLeast { limit } => measured >= limit,
        }
    }

    /// The reference as text (`9.81 ± 0.01`, `≤ 0.001`, ...).
    pub fn describe(&self) -> String {
        match *self {
            Check::Within {
                reference,
                tolerance,
            } => format!("{} ± {}", fmt_num(reference), fmt_num(tolerance)),
            Check::AtMost { limit } => format!("≤ {}", fmt_num(limit)),
            Check::AtLeast { limit } => format!("≥ {}", fmt_num(limit)),
        }
    }
}

/// A number with 4 significant digits.
pub fn fmt_num(x: f64) -> String {
    if x == 0.0 {
        "0".into()
    } else if x.abs() >= 1e-3 && x.abs() < 1e5 {
        format!("{:.4}", x)
            .trim_end_matches('0')
            .trim_end_matches('.')
            .to_owned()
    } else {
        format!("{x:.3e}")
    }
}

/// One case's outcome.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaseResult {
    /// Case name (stable, snake_case).
    pub name: String,
    /// What it checks, in a sentence.
    pub description: String,
    /// The unit of the measured value.
    pub unit: String,
    /// How it is judged.
    pub check: Check,
    /// What the backend produced (`None` when the case could not run).
    pub measured: Option<f64>,
    /// Pass or fail.
    pub passed: bool,
    /// Why it could not run (a backend error, an abort).
    pub error: Option<String>,
}

/// The outcome of a suite run against one backend.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Report {
    /// The backend's name.
    pub backend: String,
    /// Every case, in run order.
    pub cases: Vec<CaseResult>,
}

impl Report {
    /// Whether every case passed.
    pub fn passed(&self) -> bool {
        self.cases.iter().all(|c| c.passed)
    }
}

/// What a case function returns: the measured value, or the error that stopped it.
pub(crate) type Measured = Result<f64, SimError>;

/// A case: name, description, unit, check, and the function that measures.
pub(crate) struct Case<B: ?Sized> {
    pub(crate) name: &'static str,
    pub(crate) description: &'static str,
    pub(crate) unit: &'static str,
    pub(crate) run: fn(&B) -> (Check, Measured),
}

pub(crate) fn evaluate<B: ?Sized>(case: &Case<B>, target: &B, prefix: &str) -> CaseResult {
    let (check, measured) =
        match std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| (case.run)(target))) {
            Ok(outcome) => outcome,
            Err(_) => (
                Check::AtMost { limit: 0.0 },
                Err(SimError::Backend {
                    backend: "suite".into(),
                    message: "the case panicked".into(),
                }),
            ),
        };
    let (measured, error) = match measured {
        Ok(m) => (Some(m), None),
        Err(e) => (None, Some(e.to_string())),
    };
    CaseResult {
        name: format!("{prefix}{}", case.name),
        description: case.description.to_owned(),
        unit: case.unit.to_owned(),
        check,
        passed: measured.is_some_and(|m| check.passes(m)),
        measured,
        error,
    }
}

/// Runs the robot-independent physical cases (free fall, pendulums, PD response, limits, contact,
/// IMU, push, reset, determinism, NaN handling).
pub fn run_physics_cases(backend: &(dyn PhysicsBackend + 'static)) -> Vec<CaseResult> {
    PHYSICS_CASES
        .iter()
        .map(|case| evaluate(case, backend, ""))
        .collect()
}

/// Runs the per-robot cases: stands 10 s at its default pose, a fixed-base gravity-compensated
/// robot stays still, and the weight the ground carries equals the model's mass.
pub fn run_embodiment_cases(
    backend: &dyn PhysicsBackend,
    spec: &EmbodimentSpec,
) -> Vec<CaseResult> {
    embodiment_cases::run(backend, spec)
}

/// A markdown document comparing several reports case by case: a table (the reference column is
/// the first report's), then what each case checks.
pub fn markdown_table(reports: &[Report]) -> String {
    let names: Vec<&str> = reports.iter().map(|r| r.backend.as_str()).collect();
    let mut out = format!(
        "# Conformance: {}\n\nGenerated by `signbot conformance` (tests/conformance). Each backend ran in its own process; ✓ = within the reference's tolerance. References are analytic or the SDK's own articulated-body dynamics integrated at a fine step by the reference backend.\n\n",
        names.join(" vs ")
    );
    out.push_str("| case | reference |");
    for r in reports {
        out.push_str(&format!(" {} |", r.backend));
    }
    out.push_str("\n|---|---|");
    for _ in reports {
        out.push_str("---|");
    }
    out.push('\n');
    let Some(first) = reports.first() else {
        return out;
    };
    for (i, case) in first.cases.iter().enumerate() {
        out.push_str(&format!(
            "| `{}` | {} {} |",
            case.name,
            case.check.describe(),
            case.unit
        ));
        for r in reports {
            let cell = match r
                .cases
                .iter()
                .find(|c| c.name == case.name)
                .or(r.cases.get(i))
            {
                Some(c) => match (c.measured, &c.error) {
                    (Some(m), _) => format!("{} {}", fmt_num(m), if c.passed { "✓" } else { "✗" }),
                    (None, Some(e)) => format!(
                        "✗ {}",
                        e.replace('|', "/").chars().take(60).collect::<String>()
                    ),
                    (None, None) => "✗".into(),
                },
                None => "—".into(),
            };
            out.push_str(&format!(" {cell} |"));
        }
        out.push('\n');
    }
    out.push_str("\n## The cases\n\n");
    for case in &first.cases {
        out.push_str(&format!("- `{}`: {}\n", case.name, case.description));
    }
    out
}
