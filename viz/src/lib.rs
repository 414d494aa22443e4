//! Pictures of signbot episodes, made without a display: everything is drawn in memory with
//! embedded-graphics (built-in bitmap fonts, no system fonts) and encoded by the pure-Rust `png`
//! and `gif` crates (no C libraries).
//!
//! - [`canvas`]: an RGB8 image that embedded-graphics draws into, and its PNG encoding;
//! - [`plot`]: line plots, a [`Figure`] of stacked [`Panel`]s of [`Series`];
//! - [`animation`]: an episode as a GIF, the robot's stick figure and keypoints against the
//!   reference keypoints in a front and a side view;
//! - [`tracking`]: the tracking error of an episode over time as a figure;
//! - [`write_episode_pictures`]: both for one episode, into a folder;
//! - [`html`]: an episode as one self-contained 3-D web page (`episode.html`, three.js inlined).
//!
//! Every file is written atomically ([`signbot::fs::write_atomically`]); a trajectory that
//! cannot be drawn (no tick, arrays of the wrong length, NaN positions) is a [`VizError`], and
//! nothing is written then.

#![warn(missing_docs)]

pub mod animation;
pub mod canvas;
mod check;
mod error;
pub mod html;
pub mod plot;
#[cfg(test)]
mod testutil;
pub mod tracking;

use std::path::{Path, PathBuf};

pub use animation::{AnimationOptions, EpisodeAnimation};
pub use canvas::Canvas;
/// The drawing library, for drawing more on a [`Canvas`] with the same version.
pub use embedded_graphics;
pub use embedded_graphics::pixelcolor::{Rgb888, RgbColor};
pub use error::VizError;
pub use html::{write_episode_page, EpisodePage, GlossSpan, PageOptions, EPISODE_HTML};
pub use plot::{Figure, Panel, Series};
pub use tracking::tracking_error_figure;

use signbot::control::episode::Trajectory;
use signbot::embodiment::EmbodimentSpec;

/// The animation's file name in the folder of [`write_episode_pictures`].
pub const EPISODE_GIF: &str = "episode.gif";
/// The tracking figure's file name in the folder of [`write_episode_pictures`].
pub const TRACKING_ERROR_PNG: &str = "tracking_error.png";
/// The tracking figure's width \[px\].
pub const TRACKING_ERROR_WIDTH: u32 = 900;

/// The files [`write_episode_pictures`] wrote.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct EpisodePictures {
    /// The animation ([`EPISODE_GIF`]).
    pub animation: PathBuf,
    /// The tracking error figure ([`TRACKING_ERROR_PNG`]).
    pub tracking_error: PathBuf,
}

/// Writes the pictures of one episode into `dir` (created if missing): the animation
/// `episode.gif` ([`EpisodeAnimation`] with the default [`AnimationOptions`]) and the tracking
/// error figure `tracking_error.png` ([`tracking_error_figure`], 900 px wide).
///
/// Both are drawn and encoded before anything is written, and written atomically; on any error
/// neither file (nor a folder this call created) is left.
///
/// # Example
/// ```
/// use signbot::control::episode::Trajectory;
///
/// // Two seconds of the Linker hand closing its index finger, by hand (a recorded episode,
/// // `EpisodeRunner::run(..).trajectory`, has the same shape).
/// let spec = signbot_embodiment_linker_hand::right().unwrap();
/// let model = spec.model();
/// let index = model.dof_id("index_joint1").unwrap();
/// let mut trajectory = Trajectory {
///     dof_names: model.dof_names().map(str::to_owned).collect(),
///     keypoint_names: vec!["wrist".into(), "tip".into()],
///     ..Trajectory::default()
/// };
/// for tick in 1..=100 {
///     let t = tick as f64 * 0.02;
///     let mut q = spec.default_pose().to_vec();
///     q[index] = 0.4 * t;
///     trajectory.time.push(t);
///     trajectory.q.extend_from_slice(&q);
///     trajectory.q_reference.extend_from_slice(&q);
///     trajectory.base_position.extend_from_slice(&[0.0; 3]);
///     trajectory.base_orientation_xyzw.extend_from_slice(&[0.0, 0.0, 0.0, 1.0]);
///     trajectory.keypoints.extend_from_slice(&[0.0, 0.0, 0.0, 0.02, 0.0, 0.15 - 0.02 * t]);
///     trajectory.reference_keypoints.extend_from_slice(&[0.0, 0.0, 0.0, 0.02, 0.0, 0.15 - 0.03 * t]);
/// }
///
/// let dir = tempfile::tempdir().unwrap();
/// let written = signbot_viz::write_episode_pictures(&spec, &trajectory, dir.path()).unwrap();
/// assert_eq!(written.animation, dir.path().join("episode.gif"));
/// assert_eq!(&std::fs::read(&written.animation).unwrap()[..6], b"GIF89a");
/// assert_eq!(&std::fs::read(&written.tracking_error).unwrap()[1..4], b"PNG");
///
/// // A trajectory with a NaN is refused, and nothing is written.
/// trajectory.q[3] = f64::NAN;
/// let other = dir.path().join("bad");
/// assert!(signbot_viz::write_episode_pictures(&spec, &trajectory, &other).is_err());
/// assert!(!other.exists());
/// ```
pub fn write_episode_pictures(
    spec: &EmbodimentSpec,
    trajectory: &Trajectory,
    dir: &Path,
) -> Result<EpisodePictures, VizError> {
    let animation = EpisodeAnimation::new(spec, trajectory)?;
    let figure = tracking_error_figure(spec, trajectory)?;
    let gif = animation.encode_gif(animation.options())?;
    let png = figure.render_png(
        TRACKING_ERROR_WIDTH,
        tracking::figure_height(figure.panels.len()),
    )?;

    let created = !dir.exists();
    std::fs::create_dir_all(dir).map_err(|e| VizError::io(dir, e))?;
    let pictures = EpisodePictures {
        animation: dir.join(EPISODE_GIF),
        tracking_error: dir.join(TRACKING_ERROR_PNG),
    };
    let result = signbot::fs::write_atomically(&pictures.animation, &gif)
        .map_err(|e| VizError::io(&pictures.animation, e))
        .and_then(|()| {
            signbot::fs::write_atomically(&pictures.tracking_error, &png).map_err(|e| {
                let _ = std::fs::remove_file(&pictures.animation);
                VizError::io(&pictures.tracking_error, e)
            })
        });
    if result.is_err() && created {
        let _ = std::fs::remove_dir(dir);
    }
    result.map(|()| pictures)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::animation::{REFERENCE_KEYPOINT, ROBOT_KEYPOINT, ROBOT_LINK};
    use crate::plot::COLOURS;
    use crate::testutil::{h1_waving, hand, hand_episode, Gif};
    use embedded_graphics::primitives::PointsIter;

    fn decode_png(bytes: &[u8]) -> (u32, u32, Vec<u8>) {
        let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
            .read_info()
            .unwrap();
        let mut buf = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut buf).unwrap();
        assert_eq!(info.color_type, png::ColorType::Rgb);
        buf.truncate(info.buffer_size());
        (info.width, info.height, buf)
    }

    #[test]
    fn pictures_of_a_real_hand_episode_show_their_colours_where_they_belong() {
        let (spec, tr) = hand_episode(1.0);
        assert_eq!(tr.time.len(), 50);
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("pictures");
        let written = write_episode_pictures(&spec, &tr, &out).unwrap();
        assert_eq!(written.animation, out.join("episode.gif"));
        assert_eq!(written.tracking_error, out.join("tracking_error.png"));
        let mut names: Vec<_> = std::fs::read_dir(&out)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        names.sort();
        assert_eq!(names, ["episode.gif", "tracking_error.png"]);

        // The GIF: 0.02 s to 1.00 s at 15 fps; every frame has the robot and the reference.
        let gif = Gif::decode(&std::fs::read(&written.animation).unwrap());
        assert_eq!((gif.width, gif.height), (720, 400));
        assert_eq!(gif.frames.len(), 15);
        assert!(gif.infinite && gif.delays.iter().all(|&d| d == 7));
        let anim = EpisodeAnimation::new(&spec, &tr).unwrap();
        let layout = anim.layout(anim.options());
        for (f, frame) in gif.frames.iter().enumerate() {
            for colour in [ROBOT_LINK, ROBOT_KEYPOINT, REFERENCE_KEYPOINT] {
                let index = gif.index_of(colour);
                for view in &layout.views {
                    let n = view
                        .points()
                        .filter(|p| frame[p.y as usize * gif.width + p.x as usize] == index)
                        .count();
                    assert!(n > 30, "frame {f}: {n} pixels of {colour:?}");
                }
            }
        }
        // The hand closes: the first and last frames differ inside the views.
        let (first, last) = (&gif.frames[0], &gif.frames[14]);
        let differ = layout.views[0]
            .points()
            .filter(|p| {
                let i = p.y as usize * gif.width + p.x as usize;
                first[i] != last[i]
            })
            .count();
        assert!(differ > 100, "{differ}");

        // The PNG: a fixed base has two panels (keypoints, joints); each series' colour is
        // inside its panel's plot area.
        let (w, h, px) = decode_png(&std::fs::read(&written.tracking_error).unwrap());
        let figure = tracking_error_figure(&spec, &tr).unwrap();
        assert_eq!(figure.panels.len(), 2);
        assert_eq!((w, h), (900, tracking::figure_height(2)));
        let areas = figure.panel_areas(w, h);
        let count = |colour: Rgb888, a: &plot::PanelArea| {
            let mut n = 0;
            for y in a.top..=a.bottom {
                for x in a.left..=a.right {
                    let i = 3 * (y as usize * w as usize + x as usize);
                    n += usize::from(px[i..i + 3] == [colour.r(), colour.g(), colour.b()]);
                }
            }
            n
        };
        assert!(count(COLOURS[0], &areas[0]) > 300, "mean keypoint distance");
        assert!(count(COLOURS[1], &areas[0]) > 300, "max keypoint distance");
        assert!(count(COLOURS[0], &areas[1]) > 300, "upper-body joint error");
        // The hand has no lower body.
        assert_eq!(count(COLOURS[1], &areas[1]), 0);
    }

    #[test]
    // One table of bad trajectories, a case per error.
    #[allow(clippy::too_many_lines)]
    fn bad_trajectories_are_errors_and_leave_no_file() {
        let (spec, good) = h1_waving(0.3);
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path().join("out");
        let dof = good.dof_names.len();
        type Expected = fn(&VizError) -> bool;
        let cases: Vec<(&str, Trajectory, Expected)> = vec![
            (
                "no tick",
                Trajectory {
                    dof_names: good.dof_names.clone(),
                    ..Trajectory::default()
                },
                |e| matches!(e, VizError::NoTicks { .. }),
            ),
            (
                "q one short",
                Trajectory {
                    q: good.q[1..].to_vec(),
                    ..good.clone()
                },
                |e| matches!(e, VizError::SizeMismatch { array: "q", .. }),
            ),
            (
                "keypoints of another count",
                Trajectory {
                    keypoint_names: good.keypoint_names[1..].to_vec(),
                    ..good.clone()
                },
                |e| {
                    matches!(
                        e,
                        VizError::SizeMismatch {
                            array: "keypoints",
                            ..
                        }
                    )
                },
            ),
            (
                "base poses missing",
                Trajectory {
                    base_orientation_xyzw: vec![],
                    ..good.clone()
                },
                |e| {
                    matches!(
                        e,
                        VizError::SizeMismatch {
                            array: "base_orientation_xyzw",
                            ..
                        }
                    )
                },
            ),
            (
                "NaN joint position",
                {
                    let mut t = good.clone();
                    t.q[dof + 7] = f64::NAN;
                    t
                },
                |e| {
                    matches!(
                        e,
                        VizError::NotFinite {
                            array: "q",
                            tick: 1,
                            index: 7
                        }
                    )
                },
            ),
            (
                "NaN reference keypoint",
                {
                    let mut t = good.clone();
                    t.reference_keypoints[5] = f64::INFINITY;
                    t
                },
                |e| {
                    matches!(
                        e,
                        VizError::NotFinite {
                            array: "reference_keypoints",
                            tick: 0,
                            ..
                        }
                    )
                },
            ),
            (
                "NaN base position",
                {
                    let mut t = good.clone();
                    t.base_position[2] = f64::NAN;
                    t
                },
                |e| {
                    matches!(
                        e,
                        VizError::NotFinite {
                            array: "base_position",
                            ..
                        }
                    )
                },
            ),
            (
                "time running backwards",
                {
                    let mut t = good.clone();
                    t.time.swap(3, 4);
                    t
                },
                |e| {
                    matches!(
                        e,
                        VizError::InvalidValue {
                            array: "time",
                            tick: 4,
                            ..
                        }
                    )
                },
            ),
            (
                "zero quaternion",
                {
                    let mut t = good.clone();
                    t.base_orientation_xyzw[4..8].fill(0.0);
                    t
                },
                |e| {
                    matches!(
                        e,
                        VizError::InvalidValue {
                            array: "base_orientation_xyzw",
                            tick: 1,
                            ..
                        }
                    )
                },
            ),
            (
                "DoFs renamed",
                {
                    let mut t = good.clone();
                    t.dof_names.swap(0, 1);
                    t
                },
                |e| matches!(e, VizError::WrongEmbodiment { .. }),
            ),
        ];
        for (what, t, expected) in &cases {
            let e = write_episode_pictures(&spec, t, &out).unwrap_err();
            assert!(expected(&e), "{what}: {e}");
            assert!(!e.to_string().is_empty());
            assert!(EpisodeAnimation::new(&spec, t).is_err(), "{what}");
            assert!(tracking_error_figure(&spec, t).is_err(), "{what}");
            assert!(!out.exists(), "{what}: something was written");
        }
        // Another robot's trajectory.
        let e = write_episode_pictures(&hand(), &good, &out).unwrap_err();
        assert!(matches!(e, VizError::WrongEmbodiment { .. }), "{e}");
        // A folder that exists is left as it was, without the files.
        std::fs::create_dir(&out).unwrap();
        assert!(write_episode_pictures(&spec, &cases[1].1, &out).is_err());
        assert_eq!(std::fs::read_dir(&out).unwrap().count(), 0);
        // A folder that cannot be made: an I/O error, nothing written.
        let file = dir.path().join("a_file");
        std::fs::write(&file, b"x").unwrap();
        let e = write_episode_pictures(&spec, &good, &file.join("sub")).unwrap_err();
        assert!(matches!(e, VizError::Io { .. }), "{e}");
        assert_eq!(std::fs::read(&file).unwrap(), b"x");
    }
}
