//! The crate's error type and its conversion to the SDK's [`CerebralError`] at the trait
//! boundary.

use std::path::PathBuf;

use signbot::cerebral::CerebralError;

/// A sign lexicon (or handshape inventory) that cannot be loaded: every message names the file,
/// the sign (by gloss, or by position when it has none) and the field at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LexiconError {
    /// The TOML text does not parse or does not have the documented shape.
    #[error("{source_name}: {detail}")]
    Syntax {
        /// The file (or `<toml>`).
        source_name: String,
        /// The TOML parser's message.
        detail: String,
    },
    /// A field of a sign is missing or invalid.
    #[error("{source_name}: sign {sign}: {field}: {detail}")]
    Sign {
        /// The file.
        source_name: String,
        /// The gloss of the sign (or `#index` when it has none).
        sign: String,
        /// The field (e.g. `movement[1].to`).
        field: String,
        /// What is wrong.
        detail: String,
    },
    /// A handshape of the inventory is invalid.
    #[error("{source_name}: handshape {handshape}: {field}: {detail}")]
    Handshape {
        /// The file.
        source_name: String,
        /// The handshape's name.
        handshape: String,
        /// The field.
        field: String,
        /// What is wrong.
        detail: String,
    },
    /// Two signs claim the same gloss.
    #[error("{source_name}: gloss {gloss} is defined twice")]
    DuplicateGloss {
        /// The file.
        source_name: String,
        /// The gloss.
        gloss: String,
    },
}

/// A failure inside this crate's generators and translator.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A lexicon or handshape inventory is invalid.
    #[error(transparent)]
    Lexicon(#[from] LexiconError),
    /// Nothing to sign: the text has no word that can be signed or spelled.
    #[error("nothing to sign in {text:?}")]
    NothingToSign {
        /// The text.
        text: String,
    },
    /// A word has no sign and cannot be fingerspelled (a character with no handshape).
    #[error(
        "no sign for {word:?} and it cannot be fingerspelled ({character:?} has no handshape)"
    )]
    Unspellable {
        /// The word.
        word: String,
        /// The first character without a handshape.
        character: char,
    },
    /// A dictionary folder, index or clip cannot be used.
    #[error("dictionary {path}: {detail}")]
    Dictionary {
        /// The folder, index file or clip at fault.
        path: PathBuf,
        /// What is wrong (with the index line when it is the index's fault).
        detail: String,
    },
    /// A dictionary index has no row for the language pair asked for.
    #[error(
        "dictionary {path}: no entries for signed language {signed_language:?} with spoken \
         language {spoken_language:?}; the index has (signed/spoken): {}",
        available.join(", ")
    )]
    LanguagePair {
        /// The index file.
        path: PathBuf,
        /// The signed language asked for.
        signed_language: String,
        /// The spoken language asked for.
        spoken_language: String,
        /// The pairs the index has, as `signed/spoken` (`ase/en`).
        available: Vec<String>,
    },
    /// A word has no entry and its letters are not all in the manual alphabet.
    #[error(
        "cannot fingerspell {word:?} in {signed_language}: no recording of the letter(s) {}",
        letters.join(", ")
    )]
    MissingLetters {
        /// The word.
        word: String,
        /// The characters without a letter entry, in order of appearance.
        letters: Vec<String>,
        /// The signed language.
        signed_language: String,
    },
    /// A clip given to the translator or the stitcher is not usable.
    #[error("invalid clip: {detail}")]
    InvalidClip {
        /// What is wrong.
        detail: String,
    },
    /// An option value is out of range.
    #[error("invalid option {option}: {detail}")]
    InvalidOption {
        /// The option.
        option: &'static str,
        /// What is wrong.
        detail: String,
    },
    /// The skeleton refused a pose (a bug guard: synthesized poses are always finite).
    #[error("skeleton: {0}")]
    Skeleton(String),
}

impl From<signbot::motion::skeleton::SkeletonError> for Error {
    fn from(e: signbot::motion::skeleton::SkeletonError) -> Self {
        Error::Skeleton(e.to_string())
    }
}

impl From<Error> for CerebralError {
    fn from(e: Error) -> Self {
        match e {
            Error::NothingToSign { .. } | Error::InvalidClip { .. } => {
                CerebralError::InvalidInput {
                    detail: e.to_string(),
                }
            }
            Error::Unspellable { .. } | Error::MissingLetters { .. } => {
                CerebralError::Unsupported {
                    detail: e.to_string(),
                }
            }
            Error::LanguagePair { .. } => CerebralError::Unsupported {
                detail: e.to_string(),
            },
            other => CerebralError::Failed {
                component: "signbot-cerebral".into(),
                message: other.to_string(),
            },
        }
    }
}
