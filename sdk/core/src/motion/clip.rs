//! A clip of SMPL-X human motion.

/// Values per frame in the SMPL-X full pose (55 joints × axis-angle).
pub const POSE_VALUES: usize = super::smplx::JOINT_COUNT * 3;

/// Human motion on the SMPL-X skeleton: per frame the full pose (55 joints, axis-angle, local to
/// the parent, in SMPL-X order: root, body, jaw, eyes, left hand, right hand) and the root
/// translation, with the body shape and the frame rate.
#[derive(Debug, Clone, PartialEq)]
pub struct SmplxClip {
    /// Frames per second, in [`crate::limits::FPS_RANGE`].
    pub fps: f64,
    /// `frames × 165` axis-angle values \[rad\], row-major by frame.
    pub poses: Vec<f64>,
    /// `frames × 3` root translation \[m\], row-major by frame.
    pub trans: Vec<f64>,
    /// Shape parameters (usually 10).
    pub betas: Vec<f64>,
    /// Whether the hand poses are absolute (`true`, flat-hand convention) or offsets from the
    /// SMPL-X mean hand (`false`, the smplx default). Carried, never guessed.
    pub flat_hand_mean: bool,
    /// The text or gloss the clip signs, when known.
    pub text: Option<String>,
}

/// Why a clip is not usable.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ClipError {
    /// A frame rate outside [`crate::limits::FPS_RANGE`] (not finite, not positive, or absurdly
    /// low or high).
    #[error(
        "fps is {}; accepted are {} to {} frames per second",
        if fps.is_finite() && *fps != 0.0 && !(1e-4..1e9).contains(&fps.abs()) {
            format!("{fps:e}")
        } else {
            fps.to_string()
        },
        crate::limits::FPS_RANGE.0,
        crate::limits::FPS_RANGE.1
    )]
    BadFps {
        /// The value.
        fps: f64,
    },
    /// No frames at all.
    #[error("the clip has no frames")]
    Empty,
    /// Array lengths that do not agree.
    #[error("{what} has {got} values, expected {expected} ({frames} frames)")]
    Shape {
        /// Which array.
        what: &'static str,
        /// Values found.
        got: usize,
        /// Values expected.
        expected: usize,
        /// Frames of the clip.
        frames: usize,
    },
    /// A NaN or infinite value.
    #[error("{what} is not finite at frame {frame}, value {index} ({value})")]
    NonFinite {
        /// Which array.
        what: &'static str,
        /// Frame.
        frame: usize,
        /// Index within the frame.
        index: usize,
        /// The value.
        value: f64,
    },
}

impl SmplxClip {
    /// Number of frames.
    pub fn frames(&self) -> usize {
        self.trans.len() / 3
    }

    /// Duration \[s\].
    pub fn duration(&self) -> f64 {
        self.frames() as f64 / self.fps
    }

    /// The 165 pose values of one frame.
    pub fn pose(&self, frame: usize) -> &[f64] {
        &self.poses[frame * POSE_VALUES..(frame + 1) * POSE_VALUES]
    }

    /// Checks shapes, frame rate ([`crate::limits::FPS_RANGE`]) and finiteness.
    pub fn validate(&self) -> Result<(), ClipError> {
        if crate::limits::check_fps("fps", self.fps).is_err() {
            return Err(ClipError::BadFps { fps: self.fps });
        }
        let frames = self.trans.len() / 3;
        if frames == 0 {
            return Err(ClipError::Empty);
        }
        if self.trans.len() != frames * 3 {
            return Err(ClipError::Shape {
                what: "trans",
                got: self.trans.len(),
                expected: frames * 3,
                frames,
            });
        }
        if self.poses.len() != frames * POSE_VALUES {
            return Err(ClipError::Shape {
                what: "poses",
                got: self.poses.len(),
                expected: frames * POSE_VALUES,
                frames,
            });
        }
        for (what, values, width) in [
            ("poses", &self.poses, POSE_VALUES),
            ("trans", &self.trans, 3),
        ] {
            if let Some(i) = values.iter().position(|x| !x.is_finite()) {
                return Err(ClipError::NonFinite {
                    what,
                    frame: i / width,
                    index: i % width,
                    value: values[i],
                });
            }
        }
        if let Some(i) = self.betas.iter().position(|x| !x.is_finite()) {
            return Err(ClipError::NonFinite {
                what: "betas",
                frame: 0,
                index: i,
                value: self.betas[i],
            });
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn clip(frames: usize) -> SmplxClip {
        SmplxClip {
            fps: 30.0,
            poses: vec![0.0; frames * POSE_VALUES],
            trans: vec![0.0; frames * 3],
            betas: vec![0.0; 10],
            flat_hand_mean: false,
            text: None,
        }
    }

    #[test]
    fn absurd_frame_rates_are_refused() {
        // 1e-6 fps made a two-frame clip last 11 days (terabytes once resampled).
        for fps in [0.0, -30.0, f64::NAN, f64::INFINITY, 1e-6, 1e300] {
            let mut c = clip(2);
            c.fps = fps;
            let e = c.validate().unwrap_err();
            assert!(matches!(e, ClipError::BadFps { .. }), "{fps}: {e}");
            assert!(e.to_string().contains("accepted are 0.1 to 10000"), "{e}");
        }
        for fps in [0.1, 24.0, 10_000.0] {
            let mut c = clip(2);
            c.fps = fps;
            assert!(c.validate().is_ok(), "{fps}");
        }
    }

    #[test]
    fn nan_is_located_by_frame_and_index() {
        let mut c = clip(4);
        c.poses[2 * POSE_VALUES + 7] = f64::NAN;
        match c.validate() {
            Err(ClipError::NonFinite {
                what: "poses",
                frame: 2,
                index: 7,
                ..
            }) => {}
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn truncated_poses_are_a_shape_error() {
        let mut c = clip(3);
        c.poses.truncate(2 * POSE_VALUES + 5);
        assert!(matches!(
            c.validate(),
            Err(ClipError::Shape { what: "poses", .. })
        ));
        assert_eq!(clip(0).validate(), Err(ClipError::Empty));
        assert!(clip(2).validate().is_ok());
    }
}
