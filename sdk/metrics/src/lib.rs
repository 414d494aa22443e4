//! Evaluation metrics of sign-language generation and translation, computed exactly as the
//! reference tools and papers compute them:
//!
//! - [`text`]: BLEU-1…4 and ROUGE-L under named conventions ([`text::TextConvention`]:
//!   `sacrebleu`, `soke`, `signjoey`, `slrt`), each with a signature string;
//! - [`motion`]: DTW-JPE and DTW-PA-JPE as SOKE defines them (per-frame translation or Umeyama
//!   alignment, accumulated DTW path cost), on keypoint sequences, SMPL-X clips (through the
//!   SDK's forward kinematics) and robot references.
//!
//! The golden values of `tests/metrics_vectors.rs` come from sacrebleu 2.6.0, rouge-score 0.1.2,
//! the PyPI `rouge` 1.0.1 package and numpy.
//!
//! # Example
//! ```
//! use signbot_metrics::text::{text_metrics, TextConvention, TextLevel};
//! let hyp = ["the cat is on the mat"];
//! let reference = ["the cat sat on the mat"];
//! let s = text_metrics(&hyp, &reference, TextConvention::Sacrebleu, TextLevel::Word).unwrap();
//! assert!((s.bleu.bleu[0] - 83.33333333333334).abs() < 1e-9);
//! assert!((s.bleu.bleu[3] - 37.99178428257963).abs() < 1e-9);
//! assert!((s.rouge_l.f - 83.33333333333334).abs() < 1e-9);
//! ```

#![warn(missing_docs)]

pub mod motion;
pub mod text;

use signbot_core::motion::skeleton::SkeletonError;
use signbot_core::motion::ClipError;

/// Why a metric cannot be computed. No input makes the metric functions panic.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MetricsError {
    /// Hypotheses and references are not parallel.
    #[error(
        "{hypotheses} hypotheses but {references} references: give exactly one reference per hypothesis"
    )]
    LengthMismatch {
        /// Number of hypotheses.
        hypotheses: usize,
        /// Number of references.
        references: usize,
    },
    /// No sentence at all.
    #[error("no sentences to score")]
    EmptyCorpus,
    /// A convention, level or part name that does not exist.
    #[error("unknown {kind} `{name}` (known: {known})")]
    UnknownName {
        /// What kind of name.
        kind: &'static str,
        /// The name given.
        name: String,
        /// The names that exist, comma-separated.
        known: String,
    },
    /// Two frames or sequences that should have the same number of joints do not.
    #[error("{what} has {got} joints, expected {expected}")]
    JointCount {
        /// What has the wrong count.
        what: String,
        /// Joints it has.
        got: usize,
        /// Joints expected.
        expected: usize,
    },
    /// Points that do not make whole frames.
    #[error("{points} points are not a whole number of frames of {joints} joints")]
    Shape {
        /// Number of points.
        points: usize,
        /// Joints per frame.
        joints: usize,
    },
    /// A sequence without frames.
    #[error("the {what} has no frames")]
    NoFrames {
        /// Which sequence.
        what: String,
    },
    /// A NaN or infinite coordinate.
    #[error("{what}: not finite at frame {frame}, joint {joint}")]
    NonFinite {
        /// Which sequence.
        what: String,
        /// Frame.
        frame: usize,
        /// Joint.
        joint: usize,
    },
    /// A DTW cost that is NaN or infinite.
    #[error("the DTW cost of prediction frame {pred_frame} and reference frame {ref_frame} is not finite")]
    NonFiniteCost {
        /// Prediction frame.
        pred_frame: usize,
        /// Reference frame.
        ref_frame: usize,
    },
    /// A joint index beyond the frame.
    #[error("joint index {joint} is out of range for frames of {joints} joints")]
    JointOutOfRange {
        /// The index.
        joint: usize,
        /// Joints per frame.
        joints: usize,
    },
    /// An empty joint subset (the mean error would be undefined).
    #[error("the joint subset is empty")]
    EmptySubset,
    /// Points whose Procrustes alignment is undefined (all at one place).
    #[error("cannot fit a similarity transform to {what}")]
    Degenerate {
        /// Which points.
        what: String,
    },
    /// Two robot references whose keypoint sets differ.
    #[error(
        "keypoint {index} is `{pred}` in the prediction but `{reference}` in the reference: the keypoint sets differ"
    )]
    KeypointName {
        /// Index of the first difference.
        index: usize,
        /// The prediction's keypoint.
        pred: String,
        /// The reference's keypoint.
        reference: String,
    },
    /// Sequences too long for DTW, which compares every prediction frame with every reference
    /// frame (time and memory grow as their product).
    #[error(
        "DTW of {pred_frames} × {ref_frames} frames is {} frame pairs, over the limit of {} \
         (about {} × {} frames; each pair is a per-frame alignment and error): shorten or \
         subsample the clips", pred_frames.saturating_mul(*ref_frames), crate::motion::MAX_DTW_CELLS,
         crate::motion::MAX_DTW_SIDE, crate::motion::MAX_DTW_SIDE
    )]
    TooLong {
        /// Prediction frames.
        pred_frames: usize,
        /// Reference frames.
        ref_frames: usize,
    },
    /// A sentence pair too long for ROUGE-L's longest common subsequence, which compares every
    /// word of one with every word of the other (time grows as their product).
    #[error(
        "ROUGE-L of a sentence pair of {hyp_words} × {ref_words} words is {} word pairs, over \
         the limit of {}: split the line into sentences",
        hyp_words.saturating_mul(*ref_words), crate::text::MAX_LCS_CELLS
    )]
    SentenceTooLong {
        /// Words of the first text (hypothesis or reference, as the convention orders them).
        hyp_words: usize,
        /// Words of the second.
        ref_words: usize,
    },
    /// An SMPL-X clip that is not usable.
    #[error("invalid clip: {source}")]
    InvalidClip {
        /// What is wrong with it.
        #[source]
        source: ClipError,
    },
    /// Forward kinematics refused a frame (e.g. a mean-relative hand pose without a hand mean).
    #[error("{part} keypoints, frame {frame}: {source}")]
    Kinematics {
        /// The part being evaluated.
        part: &'static str,
        /// The frame.
        frame: usize,
        /// The kinematics error.
        #[source]
        source: SkeletonError,
    },
}
