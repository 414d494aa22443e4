//! `signbot view`: a recorded episode (`trajectory.json`) as one self-contained 3-D web page
//! (`episode.html`, [`signbot_viz::html`]).

use std::path::{Path, PathBuf};

use signbot::control::episode::Trajectory;
use signbot::limits;
use signbot::motion::io::read_reference;
use signbot_viz::html::{EpisodePage, PageOptions};

use crate::{embodiment_cmd, files};

/// What `view` was asked to do.
#[derive(Debug, clap::Args)]
pub(crate) struct ViewArgs {
    /// The episode: a trajectory.json that `signbot run` or `chat` wrote.
    #[arg(value_name = "TRAJECTORY")]
    pub(crate) trajectory: PathBuf,
    /// The robot reference the episode followed (.sbm or .json): its text is the caption, and
    /// its embodiment is the default of --embodiment.
    #[arg(long, value_name = "PATH")]
    pub(crate) reference: Option<PathBuf>,
    /// Embodiment: a built-in name (h1, w1, linker_hand, ...) or a manifest file (default: the
    /// reference's).
    #[arg(long)]
    pub(crate) embodiment: Option<String>,
    /// The page to write.
    #[arg(long, value_name = "PATH", default_value = "episode.html")]
    pub(crate) out: PathBuf,
    /// The text being signed, for the caption (default: the reference's).
    #[arg(long)]
    pub(crate) text: Option<String>,
    /// Leave out the translucent ghost of the reference pose.
    #[arg(long)]
    pub(crate) no_ghost: bool,
}

pub(crate) fn run(args: &ViewArgs, plugins: &[PathBuf]) -> Result<(), String> {
    let mut inputs: Vec<&Path> = vec![args.trajectory.as_path()];
    inputs.extend(args.reference.as_deref());
    if let Some(e) = &args.embodiment {
        inputs.push(Path::new(e));
    }
    files::check_output_file("--out", &args.out, &inputs)?;

    let reference = args
        .reference
        .as_deref()
        .map(|p| read_reference(p).map_err(|e| format!("--reference {}: {e}", p.display())))
        .transpose()?;
    let embodiment = match (&args.embodiment, &reference) {
        (Some(e), _) => e.clone(),
        (None, Some(r)) => r.embodiment.clone(),
        (None, None) => {
            return Err("--embodiment is needed (or --reference, whose embodiment is used)".into())
        }
    };
    let spec = embodiment_cmd::load(plugins, &embodiment)?;
    if let Some(r) = &reference {
        if r.embodiment != spec.name() {
            return Err(format!(
                "--reference is a reference of {}, the embodiment is {}",
                r.embodiment,
                spec.name()
            ));
        }
    }
    let trajectory = read_trajectory(&args.trajectory)?;
    let options = PageOptions {
        title: Some(format!(
            "{}: {}",
            spec.name(),
            args.trajectory
                .file_name()
                .map_or_else(String::new, |n| n.to_string_lossy().into_owned())
        )),
        text: args
            .text
            .clone()
            .or_else(|| reference.as_ref().and_then(|r| r.text.clone())),
        ghost: !args.no_ghost,
        ..PageOptions::default()
    };
    let page = EpisodePage::new(&spec, &trajectory, &options).map_err(|e| {
        format!(
            "{} cannot be drawn as an episode of {}: {e}",
            args.trajectory.display(),
            spec.name()
        )
    })?;
    files::write_atomically(&args.out, page.html())?;
    stdoutln!(
        "{} ({} ticks of {}, {:.1} MB)",
        args.out.display(),
        page.stored_ticks(),
        spec.name(),
        page.html().len() as f64 / 1e6
    );
    Ok(())
}

/// Reads a trajectory.json (bounded by [`limits::max_input_bytes`]).
fn read_trajectory(path: &Path) -> Result<Trajectory, String> {
    let bytes = limits::read_bounded(path, limits::max_input_bytes()).map_err(|e| e.to_string())?;
    serde_json::from_slice(&bytes).map_err(|e| {
        format!(
            "{} is not a trajectory.json: {e}{}",
            path.display(),
            if e.is_eof() {
                " (the file is truncated)"
            } else {
                ""
            }
        )
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh folder under the system's temp folder, removed on drop.
    struct Scratch(PathBuf);

    impl Scratch {
        fn new(name: &str) -> Self {
            let dir = std::env::temp_dir().join(format!(
                "signbot-view-{name}-{}-{:?}",
                std::process::id(),
                std::time::SystemTime::now()
            ));
            std::fs::create_dir_all(&dir).unwrap();
            Self(dir)
        }
    }

    impl Drop for Scratch {
        fn drop(&mut self) {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }

    /// Two ticks of the Linker hand at its default pose, as trajectory.json text.
    fn hand_trajectory() -> String {
        let spec = embodiment_cmd::load(&[], "linker_hand").unwrap();
        let pose = spec.default_pose().to_vec();
        let t = Trajectory {
            dof_names: spec.model().dof_names().map(str::to_owned).collect(),
            time: vec![0.02, 0.04],
            q: [pose.clone(), pose.clone()].concat(),
            q_reference: [pose.clone(), pose].concat(),
            base_position: vec![0.0; 6],
            base_orientation_xyzw: [0.0, 0.0, 0.0, 1.0].repeat(2),
            ..Trajectory::default()
        };
        serde_json::to_string(&t).unwrap()
    }

    fn args(dir: &Path, embodiment: &str) -> ViewArgs {
        ViewArgs {
            trajectory: dir.join("trajectory.json"),
            reference: None,
            embodiment: Some(embodiment.into()),
            out: dir.join("episode.html"),
            text: Some("hello".into()),
            no_ghost: false,
        }
    }

    #[test]
    fn a_trajectory_becomes_a_page() {
        let s = Scratch::new("good");
        std::fs::write(s.0.join("trajectory.json"), hand_trajectory()).unwrap();
        run(&args(&s.0, "linker_hand"), &[]).unwrap();
        let html = std::fs::read_to_string(s.0.join("episode.html")).unwrap();
        assert!(html.starts_with("<!DOCTYPE html>") && html.contains("\"text\":\"hello\""));
    }

    #[test]
    fn bad_input_is_a_clear_error_and_no_page() {
        let s = Scratch::new("bad");
        let text = hand_trajectory();
        let out = s.0.join("episode.html");
        // Truncated.
        std::fs::write(s.0.join("trajectory.json"), &text[..text.len() / 2]).unwrap();
        let e = run(&args(&s.0, "linker_hand"), &[]).unwrap_err();
        assert!(e.contains("truncated"), "{e}");
        assert!(!out.exists());
        // Another robot's.
        std::fs::write(s.0.join("trajectory.json"), &text).unwrap();
        let e = run(&args(&s.0, "h1"), &[]).unwrap_err();
        assert!(e.contains("cannot be drawn as an episode of h1"), "{e}");
        assert!(!out.exists());
        // A null where a joint position belongs (JSON has no NaN).
        let nan = text.replacen("\"q\":[", "\"q\":[null,", 1);
        std::fs::write(s.0.join("trajectory.json"), nan).unwrap();
        assert!(run(&args(&s.0, "linker_hand"), &[]).is_err());
        assert!(!out.exists());
        // No embodiment and no reference.
        let mut a = args(&s.0, "linker_hand");
        a.embodiment = None;
        let e = run(&a, &[]).unwrap_err();
        assert!(e.contains("--embodiment"), "{e}");
        // The output may not be the input.
        std::fs::write(s.0.join("trajectory.json"), &text).unwrap();
        let mut a = args(&s.0, "linker_hand");
        a.out = a.trajectory.clone();
        assert!(run(&a, &[]).is_err());
        assert_eq!(std::fs::read_to_string(&a.trajectory).unwrap(), text);
    }
}
