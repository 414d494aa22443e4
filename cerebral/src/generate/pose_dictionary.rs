//! [`PoseDictionary`]: text → human keypoints from real signers' recordings, in the format of
//! spoken-to-signed's lexicons (its `fingerspelling_lexicon`, or any folder of `.pose` files with
//! the same index), looked up and stitched as spoken-to-signed does.
//!
//! # Folder and index
//! A folder holds `index.csv` (UTF-8, at most [`PoseDictionary::MAX_INDEX_BYTES`]) and the
//! `.pose` files (pose-format, MediaPipe holistic; read with
//! [`signbot::motion::io::read_keypoint_clip`] when first needed). The first line names the
//! columns, in any order: `path,spoken_language,signed_language,start,end,words,glosses,priority`
//! are required, `segment_start,segment_end` optional (as in spoken-to-signed's
//! `lookup.py`). `path` is relative to the folder (and stays inside it); `start`/`end` \[ms,
//! integers\] cut the recording (start frame ⌊start / (1000/fps)⌋, end frame
//! ⌊end / (1000/fps)⌋, clamped to the recording; `end` ≤ 0: to its end); `priority` (integer,
//! lower first) orders rows of the same word; `segment_start`/`segment_end`, when they differ
//! from `start`/`end`, give the signing span used for trimming. A file may be listed once per
//! spoken language; it is read once. Every row of the index is checked when it is opened (a
//! malformed row is an error naming its line), whatever its language pair.
//!
//! # Lookup (spoken-to-signed's `PoseLookup.lookup`)
//! The text is tokenized by the lexicon generator's glosser ([`crate::gloss`]); punctuation is
//! skipped. For each token, first hit wins: (0) the longest run of tokens that is a multi-word
//! entry (an extension, as in [`super::LexiconGenerator`]); (1) the words index with the word;
//! (2) the glosses index with the word; (3) the glosses index with each candidate of the lemma
//! (spoken-to-signed's `gloss_candidates`); (4) fingerspelling. All lookups ignore case; among
//! rows of one key the lowest priority wins, a row whose term is written exactly as the query
//! before the others of that priority.
//!
//! # Fingerspelling (`FingerspellingPoseLookup`)
//! The manual alphabet is the pair's single-character entries; when every entry of the pair has
//! at most three characters (a manual alphabet such as spoken-to-signed's fingerspelling
//! lexicon, with `SCH`, `Ch`, `Lj`), every entry is a letter. A word is spelled by its letters
//! and digits only (`o'neil` → `oneil`): the alphabet's keys are tried longest first, the first
//! key that occurs in the word is signed with what comes before spelled first and what follows
//! after. A word with characters the alphabet lacks is an error naming the word and each
//! missing character ([`Error::MissingLetters`]). The last letter is stretched ×2 in time; the
//! letters are stitched (below) into one sign, which enters the sentence without being capped
//! again (the deviation of [`crate::synth::stitch`], after sign.mt's issues #39 and #42).
//!
//! # Concatenation (`concatenate.py`, `smoothing.py`)
//! | step | spoken-to-signed | here |
//! |---|---|---|
//! | normalise | shoulder midpoint and width per pose | the reader centres each clip on its shoulders; every sign is scaled to the first sign's mean shoulder width and resampled to its frame rate |
//! | trim | per hand the frames where the wrist is above the elbow ±5 frames, within the frames where the wrist is seen; the union of the hands; the whole clip when no hand is active; the first sign keeps its onset, the last its offset | the same with "seen" = the hand's 21 landmarks are present ([`active_span`]); by default the onset and offset are trimmed too (a deviation: the clip starts and ends signing, not with hands missing or at rest; [`PoseStitchOptions::keep_rest_ends`] keeps them) |
//! | cap | a sign longer than 0.8 s is resampled to round(0.8·fps) frames | the same (linear interpolation; a hand present in only one of two neighbouring frames takes the nearer frame's state) |
//! | seam | best connection point in windows of ⌈min(0.3·fps, 0.3·len)⌉ frames: the RMS distance of the points seen in both frames, face excluded; the first sign cut before i*, the next from j* | the same over shoulders, elbows, wrists, hips and both hands |
//! | gap | int(0.07·fps) frames, linearly interpolated | the same; a hand missing on either side stays missing in the gap |
//! | smooth | Butterworth order 4 at 6 Hz, zero-phase `filtfilt`, non-face points; Savitzky–Golay (3, 1) for ≤ 15 frames; a single sign is not smoothed | the same filters ([`crate::synth::stitch::filtfilt`]) on the body points but the chin and on each run of frames in which a hand is present |
//! | correct wrists | the body's wrist taken from the hand | each hand moved onto the body's wrist (the reader's convention) |
//! | hide idle hands | a hand whose wrist is below 15 % of the hip-to-shoulder height is hidden; shown runs shorter than 0.2 s hidden too | the same ([`PoseStitchOptions::hide_idle_hands`]) |
//!
//! # Example
//! ```no_run
//! use std::path::Path;
//! use signbot_cerebral::generate::pose_dictionary::PoseDictionary;
//!
//! let dir = std::env::var("SIGNBOT_FINGERSPELLING_LEXICON").unwrap();
//! let dictionary = PoseDictionary::open(Path::new(&dir), "ase", "en").unwrap();
//! let signed = dictionary.sign("cab").unwrap();
//! assert_eq!(signed.glosses, ["fs:C-A-B"]);
//! println!("{} frames at {} fps", signed.clip.frames(), signed.clip.fps);
//! ```

use std::collections::{BTreeSet, HashMap};
use std::io::Read;
use std::path::{Component, Path, PathBuf};
use std::sync::{Arc, Mutex};

use nalgebra::Vector3;
use signbot::motion::keypoints::{BodyPoint, KeypointClip, BODY_POINT_COUNT};
use signbot::motion::skeleton::HAND_KEYPOINT_COUNT;
use signbot::side::Side;

use super::candidates;
use super::csv::split_csv;
use crate::error::Error;
use crate::gloss::gloss;
use crate::synth::stitch::{
    butter_lowpass, connection_windows, filtfilt, savgol_3_1, StitchOptions,
};

/// Values per frame of a hand (21 landmarks × 3).
const HAND_VALUES: usize = HAND_KEYPOINT_COUNT * 3;
/// Values per frame of the body.
const BODY_VALUES: usize = BODY_POINT_COUNT * 3;
/// The trimming margin of the elbow heuristic \[frames\].
const SPAN_MARGIN: usize = 5;
/// The columns every index must have.
const REQUIRED_COLUMNS: [&str; 8] = [
    "path",
    "spoken_language",
    "signed_language",
    "start",
    "end",
    "words",
    "glosses",
    "priority",
];

/// One row of the index (of the dictionary's language pair).
#[derive(Debug, Clone, PartialEq)]
pub struct PoseEntry {
    /// The `.pose` file, relative to the folder, as the index writes it.
    pub path: PathBuf,
    /// The word or phrase as written (`A`, `hello`, `thank you`).
    pub word: String,
    /// Its gloss as written (the word when the index leaves it empty).
    pub gloss: String,
    /// Start of the sign in the file \[ms\].
    pub start_ms: i64,
    /// End \[ms\] (≤ 0: the end of the file).
    pub end_ms: i64,
    /// The signing span \[ms\], when the index gives one that differs from `start`/`end`.
    pub segment_ms: Option<(i64, i64)>,
    /// Lower is preferred.
    pub priority: i64,
    /// Line of the index (1-based).
    pub line: usize,
}

/// How recordings are concatenated (spoken-to-signed's defaults; see the [module docs](self)).
#[derive(Debug, Clone, PartialEq)]
pub struct PoseStitchOptions {
    /// Trimming, duration cap, seam window, gap and smoothing (the SMPL-X stitcher's options,
    /// with the same meaning).
    pub stitch: StitchOptions,
    /// Keep the first sign's onset and the last sign's offset (spoken-to-signed; default false:
    /// trimmed like the rest).
    pub keep_rest_ends: bool,
    /// Hide a hand hanging at rest (spoken-to-signed's `hide_lowered_hands`; default true).
    pub hide_idle_hands: bool,
    /// The wrist height below which a hand is idle, as a fraction of the hip-to-shoulder height
    /// (default 0.15).
    pub idle_hand_height: f64,
    /// Shown runs of a hand shorter than this \[s\] are hidden too (default 0.2).
    pub min_show_seconds: f64,
    /// The time stretch of a fingerspelled word's last letter (default 2).
    pub last_letter_stretch: f64,
}

impl Default for PoseStitchOptions {
    fn default() -> Self {
        Self {
            stitch: StitchOptions::default(),
            keep_rest_ends: false,
            hide_idle_hands: true,
            idle_hand_height: 0.15,
            min_show_seconds: 0.2,
            last_letter_stretch: 2.0,
        }
    }
}

impl PoseStitchOptions {
    fn validate(&self) -> Result<(), Error> {
        let s = &self.stitch;
        let checks: [(&'static str, f64, bool); 6] = [
            (
                "gap_seconds",
                s.gap_seconds,
                s.gap_seconds >= 0.0 && s.gap_seconds < 2.0,
            ),
            ("window", s.window, s.window > 0.0 && s.window <= 1.0),
            (
                "max_sign_seconds",
                s.max_sign_seconds.unwrap_or(1.0),
                s.max_sign_seconds.is_none_or(|m| m > 0.0 && m < 60.0),
            ),
            (
                "cutoff_hz",
                s.cutoff_hz.unwrap_or(1.0),
                s.cutoff_hz.is_none_or(|c| c > 0.0) && (1..=8).contains(&s.order),
            ),
            (
                "min_show_seconds",
                self.min_show_seconds,
                (0.0..10.0).contains(&self.min_show_seconds),
            ),
            (
                "last_letter_stretch",
                self.last_letter_stretch,
                (0.25..=8.0).contains(&self.last_letter_stretch),
            ),
        ];
        for (option, v, ok) in checks {
            if !(v.is_finite() && ok) {
                return Err(Error::InvalidOption {
                    option,
                    detail: format!("{v} is out of range"),
                });
            }
        }
        if !(self.idle_hand_height.is_finite() && (-1.0..=2.0).contains(&self.idle_hand_height)) {
            return Err(Error::InvalidOption {
                option: "idle_hand_height",
                detail: format!("{} is out of range", self.idle_hand_height),
            });
        }
        Ok(())
    }
}

/// A signed text: the keypoints and what signed each word.
#[derive(Debug, Clone, PartialEq)]
pub struct SignedText {
    /// The stitched keypoints, `text` set to the (trimmed) text.
    pub clip: KeypointClip,
    /// Per signed word (or phrase): the entry's gloss (`HELLO`), or `fs:` and the letters'
    /// glosses for a fingerspelled word (`fs:C-A-B`).
    pub glosses: Vec<String>,
    /// Frames `[start, end)` of each word in `clip`, in the order of `glosses` (gaps between).
    pub segments: Vec<(usize, usize)>,
}

/// Text → keypoints from a folder of recordings in spoken-to-signed's lexicon format, for one
/// language pair. See the [module docs](self).
#[derive(Debug)]
pub struct PoseDictionary {
    dir: PathBuf,
    signed_language: String,
    spoken_language: String,
    entries: Vec<PoseEntry>,
    /// Lower-case word → rows, best first.
    words: HashMap<String, Vec<usize>>,
    /// Lower-case gloss → rows, best first.
    glosses: HashMap<String, Vec<usize>>,
    /// Lower-case letter keys, longest first (index order among equals).
    alphabet: Vec<String>,
    max_phrase_words: usize,
    options: PoseStitchOptions,
    cache: Mutex<HashMap<PathBuf, Arc<KeypointClip>>>,
}

/// Whether a relative path stays inside its folder.
fn is_inside(path: &Path) -> bool {
    !path.as_os_str().is_empty()
        && path
            .components()
            .all(|c| matches!(c, Component::Normal(_) | Component::CurDir))
}

/// The rows of a key, best first: by priority (stable).
fn sort_rows(rows: &mut [usize], entries: &[PoseEntry]) {
    rows.sort_by_key(|&k| entries[k].priority);
}

impl PoseDictionary {
    /// The index file's name.
    pub const INDEX_FILE: &'static str = "index.csv";
    /// The largest index read \[bytes\] (64 MiB).
    pub const MAX_INDEX_BYTES: u64 = 64 << 20;

    /// Opens a folder's `index.csv` for one language pair (e.g. `"ase"`, `"en"`). Errors: a
    /// missing folder or index, an index larger than [`Self::MAX_INDEX_BYTES`], a malformed row
    /// (with its line), a pair the index has no row for (with the pairs it has). The `.pose`
    /// files are read when first needed.
    pub fn open(
        dir: &Path,
        signed_language: &str,
        spoken_language: &str,
    ) -> Result<PoseDictionary, Error> {
        if !dir.is_dir() {
            return Err(Error::Dictionary {
                path: dir.to_path_buf(),
                detail: "no such folder".into(),
            });
        }
        let index = dir.join(Self::INDEX_FILE);
        let text = read_bounded(&index, Self::MAX_INDEX_BYTES)?;
        let rows = parse_index(&text, &index)?;
        let mut pairs: BTreeSet<(String, String)> = BTreeSet::new();
        let mut entries = Vec::new();
        for row in rows {
            pairs.insert((row.signed.clone(), row.spoken.clone()));
            if row.signed == signed_language && row.spoken == spoken_language {
                entries.push(row.entry);
            }
        }
        if entries.is_empty() {
            return Err(Error::LanguagePair {
                path: index,
                signed_language: signed_language.to_owned(),
                spoken_language: spoken_language.to_owned(),
                available: pairs
                    .into_iter()
                    .map(|(signed, spoken)| format!("{signed}/{spoken}"))
                    .collect(),
            });
        }
        let mut words: HashMap<String, Vec<usize>> = HashMap::new();
        let mut glosses: HashMap<String, Vec<usize>> = HashMap::new();
        let mut max_phrase_words = 1;
        for (k, e) in entries.iter().enumerate() {
            let w = e.word.trim().to_lowercase();
            max_phrase_words = max_phrase_words.max(w.split_whitespace().count());
            words.entry(w).or_default().push(k);
            glosses
                .entry(e.gloss.trim().to_lowercase())
                .or_default()
                .push(k);
        }
        for rows in words.values_mut().chain(glosses.values_mut()) {
            sort_rows(rows, &entries);
        }
        // The manual alphabet, in index order, then longest first (a stable sort).
        let pure_alphabet = entries.iter().all(|e| e.word.trim().chars().count() <= 3);
        let mut alphabet: Vec<String> = Vec::new();
        for e in &entries {
            let key = e.word.trim().to_lowercase();
            let n = key.chars().count();
            let letter = n == 1 || (pure_alphabet && n > 0 && !key.contains(char::is_whitespace));
            if letter && !alphabet.contains(&key) {
                alphabet.push(key);
            }
        }
        alphabet.sort_by_key(|k| std::cmp::Reverse(k.chars().count()));
        Ok(PoseDictionary {
            dir: dir.to_path_buf(),
            signed_language: signed_language.to_owned(),
            spoken_language: spoken_language.to_owned(),
            entries,
            words,
            glosses,
            alphabet,
            max_phrase_words,
            options: PoseStitchOptions::default(),
            cache: Mutex::new(HashMap::new()),
        })
    }

    /// With other concatenation options.
    pub fn with_options(mut self, options: PoseStitchOptions) -> Self {
        self.options = options;
        self
    }

    /// The concatenation options.
    pub fn options(&self) -> &PoseStitchOptions {
        &self.options
    }

    /// The folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The signed language (`ase`).
    pub fn signed_language(&self) -> &str {
        &self.signed_language
    }

    /// The spoken language (`en`).
    pub fn spoken_language(&self) -> &str {
        &self.spoken_language
    }

    /// The language pair's rows, in index order.
    pub fn entries(&self) -> &[PoseEntry] {
        &self.entries
    }

    /// The manual alphabet's keys (lower case), longest first.
    pub fn letters(&self) -> &[String] {
        &self.alphabet
    }

    fn best(&self, rows: &[usize], term: &str) -> usize {
        let top = self.entries[rows[0]].priority;
        rows.iter()
            .copied()
            .take_while(|&k| self.entries[k].priority == top)
            .find(|&k| self.entries[k].word == term || self.entries[k].gloss == term)
            .unwrap_or(rows[0])
    }

    /// The entry for a word and its lemma in spoken-to-signed's order (words index with the
    /// word, glosses index with the word, glosses index with the lemma's candidates), ignoring
    /// case; `None` when the word would be fingerspelled.
    pub fn lookup(&self, word: &str, lemma: &str) -> Option<&PoseEntry> {
        let lookups = [
            (&self.words, word.to_owned()),
            (&self.glosses, word.to_owned()),
        ]
        .into_iter()
        .chain(candidates(lemma).into_iter().map(|c| (&self.glosses, c)));
        for (index, term) in lookups {
            if let Some(rows) = index.get(&term.to_lowercase()) {
                return Some(&self.entries[self.best(rows, &term)]);
            }
        }
        None
    }

    /// The letter entries that spell a word (see the [module docs](self)); an error naming the
    /// word and every character the alphabet lacks, or [`Error::NothingToSign`] for a word with
    /// no letter or digit.
    pub fn spell(&self, word: &str) -> Result<Vec<&PoseEntry>, Error> {
        let cleaned: String = word
            .to_lowercase()
            .chars()
            .filter(|c| c.is_alphanumeric())
            .collect();
        if cleaned.is_empty() {
            return Err(Error::NothingToSign { text: word.into() });
        }
        let mut keys = Vec::new();
        let mut missing = Vec::new();
        self.spell_into(&cleaned, &mut keys, &mut missing);
        if !missing.is_empty() {
            let mut letters: Vec<String> = Vec::new();
            for c in missing.iter().flat_map(|m| m.chars()) {
                let c = c.to_string();
                if !letters.contains(&c) {
                    letters.push(c);
                }
            }
            return Err(Error::MissingLetters {
                word: word.to_owned(),
                letters,
                signed_language: self.signed_language.clone(),
            });
        }
        Ok(keys
            .into_iter()
            .map(|k| {
                let rows = &self.words[k];
                &self.entries[self.best(rows, k)]
            })
            .collect())
    }

    fn spell_into<'a>(&'a self, w: &str, keys: &mut Vec<&'a str>, missing: &mut Vec<String>) {
        if w.is_empty() {
            return;
        }
        for key in &self.alphabet {
            if let Some(pos) = w.find(key.as_str()) {
                self.spell_into(&w[..pos], keys, missing);
                keys.push(key.as_str());
                self.spell_into(&w[pos + key.len()..], keys, missing);
                return;
            }
        }
        missing.push(w.to_owned());
    }

    /// The recording of an entry cut to its `start`/`end`, and its signing span in the cut's
    /// frames when the index gives one. The file is read once and kept.
    pub fn clip(&self, entry: &PoseEntry) -> Result<(KeypointClip, Option<(usize, usize)>), Error> {
        let file = self.dir.join(&entry.path);
        let full = {
            let mut cache = self.cache.lock().unwrap_or_else(|p| p.into_inner());
            match cache.get(&entry.path) {
                Some(c) => c.clone(),
                None => {
                    let clip = signbot::motion::io::read_keypoint_clip(&file).map_err(|e| {
                        Error::Dictionary {
                            path: file.clone(),
                            detail: format!("index line {}: {e}", entry.line),
                        }
                    })?;
                    let clip = Arc::new(clip);
                    cache.insert(entry.path.clone(), clip.clone());
                    clip
                }
            }
        };
        let frame_ms = 1000.0 / full.fps;
        let n = full.frames();
        let frame = |ms: i64| (ms as f64 / frame_ms).floor().max(0.0) as usize;
        let start = frame(entry.start_ms);
        let end = if entry.end_ms > 0 {
            frame(entry.end_ms).min(n)
        } else {
            n
        };
        if end < start + 2 {
            return Err(Error::Dictionary {
                path: file,
                detail: format!(
                    "index line {}: {}..{} ms leaves {} frame(s) of the recording's {n} at {} fps",
                    entry.line,
                    entry.start_ms,
                    entry.end_ms,
                    end.saturating_sub(start),
                    full.fps
                ),
            });
        }
        let mut cut = full.slice(start, end);
        cut.text = Some(entry.word.clone());
        if cut.hand_frames(Side::Left) + cut.hand_frames(Side::Right) == 0 {
            return Err(Error::Dictionary {
                path: file,
                detail: format!(
                    "index line {}: no hand is seen in frames {start}..{end}",
                    entry.line
                ),
            });
        }
        let span = entry.segment_ms.and_then(|(a, b)| {
            let first = frame(a).saturating_sub(start);
            let last = ((b as f64 / frame_ms).floor().max(0.0) as usize)
                .saturating_sub(start)
                .min(cut.frames());
            (last > first).then_some((first, last))
        });
        Ok((cut, span))
    }

    /// Signs a text (see the [module docs](self)): each word's entry, or its fingerspelling,
    /// concatenated into one clip labelled with the text. Errors: nothing to sign, a word that
    /// cannot be spelled (naming the missing letters), an unreadable recording.
    pub fn sign(&self, text: &str) -> Result<SignedText, Error> {
        self.options.validate()?;
        let tokens: Vec<_> = gloss(text)
            .into_iter()
            .filter(|t| !t.is_punctuation())
            .collect();
        let mut parts = Vec::new();
        let mut names = Vec::new();
        let mut i = 0;
        'tokens: while i < tokens.len() {
            for len in (2..=self.max_phrase_words.min(tokens.len() - i)).rev() {
                let phrase = tokens[i..i + len]
                    .iter()
                    .map(|t| t.word.as_str())
                    .collect::<Vec<_>>()
                    .join(" ");
                if let Some(rows) = self.words.get(&phrase) {
                    let e = &self.entries[self.best(rows, &phrase)];
                    let (clip, span) = self.clip(e)?;
                    parts.push(Part {
                        clip,
                        span,
                        cap: true,
                    });
                    names.push(e.gloss.clone());
                    i += len;
                    continue 'tokens;
                }
            }
            let t = &tokens[i];
            i += 1;
            if let Some(e) = self.lookup(&t.word, &t.gloss) {
                let (clip, span) = self.clip(e)?;
                parts.push(Part {
                    clip,
                    span,
                    cap: true,
                });
                names.push(e.gloss.clone());
                continue;
            }
            let letters = self.spell(&t.word)?;
            let (word, name) = self.spelled(&letters)?;
            parts.push(word);
            names.push(name);
        }
        if parts.is_empty() {
            return Err(Error::NothingToSign { text: text.into() });
        }
        let (mut clip, segments) = stitch_keypoints(parts, &self.options)?;
        if self.options.hide_idle_hands {
            hide_idle_hands(
                &mut clip,
                self.options.idle_hand_height,
                self.options.min_show_seconds,
            );
        }
        clip.centre_on_shoulders();
        clip.text = Some(text.trim().to_owned());
        clip.validate().map_err(|e| Error::InvalidClip {
            detail: format!("the signed {text:?}: {e}"),
        })?;
        Ok(SignedText {
            clip,
            glosses: names,
            segments,
        })
    }

    /// A fingerspelled word as one sign: the letters stitched, the last one stretched.
    fn spelled(&self, letters: &[&PoseEntry]) -> Result<(Part, String), Error> {
        let mut parts = Vec::with_capacity(letters.len());
        for (k, e) in letters.iter().enumerate() {
            let (mut clip, mut span) = self.clip(e)?;
            if k + 1 == letters.len() {
                let n = clip.frames();
                let m = ((n as f64) * self.options.last_letter_stretch)
                    .round()
                    .max(2.0) as usize;
                let scale = (m - 1) as f64 / (n - 1).max(1) as f64;
                clip = resample(&clip, m);
                span = span.map(|(a, b)| {
                    (
                        (a as f64 * scale).round() as usize,
                        ((b as f64 * scale).round() as usize).min(m),
                    )
                });
            }
            parts.push(Part {
                clip,
                span,
                cap: true,
            });
        }
        let name = format!(
            "fs:{}",
            letters
                .iter()
                .map(|e| e.gloss.as_str())
                .collect::<Vec<_>>()
                .join("-")
        );
        let (clip, _) = stitch_keypoints(parts, &self.options)?;
        Ok((
            Part {
                clip,
                span: None,
                cap: false,
            },
            name,
        ))
    }
}

/// Reads a UTF-8 file of at most `max` bytes.
fn read_bounded(path: &Path, max: u64) -> Result<String, Error> {
    let err = |detail: String| Error::Dictionary {
        path: path.to_path_buf(),
        detail,
    };
    let file = std::fs::File::open(path).map_err(|e| err(format!("cannot read the index: {e}")))?;
    let mut bytes = Vec::new();
    file.take(max + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| err(format!("cannot read the index: {e}")))?;
    if bytes.len() as u64 > max {
        return Err(err(format!(
            "the index is larger than {max} bytes; refusing to read it"
        )));
    }
    let text = String::from_utf8(bytes).map_err(|e| {
        err(format!(
            "the index is not UTF-8 (byte {})",
            e.utf8_error().valid_up_to()
        ))
    })?;
    Ok(text
        .strip_prefix('\u{feff}')
        .map(str::to_owned)
        .unwrap_or(text))
}

/// One parsed row with its language pair.
struct IndexRow {
    signed: String,
    spoken: String,
    entry: PoseEntry,
}

/// Parses the whole index (every row checked).
fn parse_index(text: &str, index: &Path) -> Result<Vec<IndexRow>, Error> {
    let err = |line: usize, detail: String| Error::Dictionary {
        path: index.to_path_buf(),
        detail: format!("line {line}: {detail}"),
    };
    let mut lines = text
        .lines()
        .enumerate()
        .map(|(i, l)| (i + 1, l.trim_end_matches('\r')))
        .filter(|(_, l)| !l.trim().is_empty());
    let Some((header_line, header)) = lines.next() else {
        return Err(Error::Dictionary {
            path: index.to_path_buf(),
            detail: "the index is empty".into(),
        });
    };
    let names: Vec<String> = split_csv(header)
        .ok_or_else(|| err(header_line, "unterminated quote".into()))?
        .into_iter()
        .map(|f| f.trim().to_lowercase())
        .collect();
    let column = |name: &str| names.iter().position(|n| n == name);
    let missing: Vec<&str> = REQUIRED_COLUMNS
        .iter()
        .copied()
        .filter(|c| column(c).is_none())
        .collect();
    if !missing.is_empty() {
        return Err(err(
            header_line,
            format!(
                "the header lacks the column(s) {}; expected {}",
                missing.join(", "),
                REQUIRED_COLUMNS.join(",")
            ),
        ));
    }
    let col = |name: &str| column(name).expect("checked above");
    let (c_path, c_spoken, c_signed) =
        (col("path"), col("spoken_language"), col("signed_language"));
    let (c_start, c_end, c_words, c_glosses, c_priority) = (
        col("start"),
        col("end"),
        col("words"),
        col("glosses"),
        col("priority"),
    );
    let (c_seg_start, c_seg_end) = (column("segment_start"), column("segment_end"));
    let mut rows = Vec::new();
    for (line, raw) in lines {
        let fields = split_csv(raw).ok_or_else(|| err(line, "unterminated quote".into()))?;
        if fields.len() != names.len() {
            return Err(err(
                line,
                format!(
                    "{} field(s), but the header has {} ({})",
                    fields.len(),
                    names.len(),
                    names.join(",")
                ),
            ));
        }
        let field = |k: usize| fields[k].trim();
        let integer = |name: &str, k: usize| -> Result<i64, Error> {
            let v = field(k);
            v.parse::<i64>()
                .map_err(|_| err(line, format!("{name} {v:?} is not an integer")))
        };
        let optional = |name: &str, k: Option<usize>| -> Result<Option<i64>, Error> {
            match k.map(field) {
                None | Some("") => Ok(None),
                Some(_) => integer(name, k.expect("some")).map(Some),
            }
        };
        let path = PathBuf::from(field(c_path));
        if !is_inside(&path) {
            return Err(err(
                line,
                format!(
                    "path {:?} must be a relative path inside the folder",
                    field(c_path)
                ),
            ));
        }
        let signed = field(c_signed).to_owned();
        let spoken = field(c_spoken).to_owned();
        if signed.is_empty() || spoken.is_empty() {
            return Err(err(line, "no signed_language or spoken_language".into()));
        }
        let word = field(c_words).to_owned();
        if word.is_empty() {
            return Err(err(line, "no words".into()));
        }
        let gloss = match field(c_glosses) {
            "" => word.clone(),
            g => g.to_owned(),
        };
        let start_ms = integer("start", c_start)?;
        let end_ms = integer("end", c_end)?;
        if start_ms < 0 || (end_ms > 0 && end_ms <= start_ms) {
            return Err(err(line, format!("start {start_ms} ms, end {end_ms} ms")));
        }
        let priority = integer("priority", c_priority)?;
        let segment_ms = match (
            optional("segment_start", c_seg_start)?,
            optional("segment_end", c_seg_end)?,
        ) {
            (None, None) => None,
            (a, b) => {
                let (a, b) = (a.unwrap_or(start_ms), b.unwrap_or(end_ms));
                if a < 0 || b <= a {
                    return Err(err(line, format!("segment {a}..{b} ms")));
                }
                ((a, b) != (start_ms, end_ms)).then_some((a, b))
            }
        };
        rows.push(IndexRow {
            signed,
            spoken,
            entry: PoseEntry {
                path,
                word,
                gloss,
                start_ms,
                end_ms,
                segment_ms,
                priority,
                line,
            },
        });
    }
    if rows.is_empty() {
        return Err(Error::Dictionary {
            path: index.to_path_buf(),
            detail: "the index has no rows".into(),
        });
    }
    Ok(rows)
}

/// One sign to concatenate.
#[derive(Debug, Clone)]
struct Part {
    clip: KeypointClip,
    span: Option<(usize, usize)>,
    cap: bool,
}

/// spoken-to-signed's elbow heuristic on keypoints: per hand, the frames in which the hand is
/// present and its wrist is above its elbow, widened by 5 frames each way but kept within the
/// frames where the hand is present; the union over both hands; the whole clip when no hand is
/// ever active. Returns `[start, end)`.
pub fn active_span(clip: &KeypointClip) -> (usize, usize) {
    let n = clip.frames();
    let mut starts = Vec::new();
    let mut ends = Vec::new();
    for side in [Side::Left, Side::Right] {
        let present = &clip.hand_present[side.index()];
        let (Some(first_seen), Some(last_seen)) = (
            present.iter().position(|&p| p),
            present.iter().rposition(|&p| p),
        ) else {
            continue;
        };
        let active: Vec<bool> = (0..n)
            .map(|f| {
                present[f]
                    && clip.body_point(f, BodyPoint::wrist(side)).z
                        > clip.body_point(f, BodyPoint::elbow(side)).z
            })
            .collect();
        if let (Some(first), Some(last)) = (
            active.iter().position(|&a| a),
            active.iter().rposition(|&a| a),
        ) {
            starts.push(first_seen.max(first.saturating_sub(SPAN_MARGIN)));
            ends.push((last_seen + 1).min(last + 1 + SPAN_MARGIN));
        }
    }
    match (starts.iter().min(), ends.iter().max()) {
        (Some(&a), Some(&b)) if b > a => (a, b),
        _ => (0, n),
    }
}

/// Resamples a clip to `frames` frames at the same fps as pose-format's `interpolate`: old
/// steps `linspace(0, 1, n)`, new steps `linspace(0, 1, frames)`, linear interpolation between
/// the two neighbours; a hand present in only one of them takes the nearer one's state.
pub fn resample(clip: &KeypointClip, frames: usize) -> KeypointClip {
    let n = clip.frames();
    let frames = frames.max(1);
    let mut out = clip.clone();
    if n == 0 {
        return out;
    }
    out.body = Vec::with_capacity(frames * BODY_VALUES);
    out.hands = [
        Vec::with_capacity(frames * HAND_VALUES),
        Vec::with_capacity(frames * HAND_VALUES),
    ];
    out.hand_present = [Vec::with_capacity(frames), Vec::with_capacity(frames)];
    for k in 0..frames {
        let s = if frames > 1 {
            k as f64 / (frames - 1) as f64
        } else {
            0.0
        };
        let x = s * (n - 1) as f64;
        let i = (x.floor() as usize).min(n.saturating_sub(2));
        let j = (i + 1).min(n - 1);
        let t = if n > 1 {
            (x - i as f64).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let lerp = |a: &[f64], b: &[f64], out: &mut Vec<f64>| {
            out.extend(a.iter().zip(b).map(|(a, b)| a + (b - a) * t));
        };
        lerp(
            &clip.body[i * BODY_VALUES..(i + 1) * BODY_VALUES],
            &clip.body[j * BODY_VALUES..(j + 1) * BODY_VALUES],
            &mut out.body,
        );
        for s in 0..2 {
            let (pa, pb) = (clip.hand_present[s][i], clip.hand_present[s][j]);
            let a = &clip.hands[s][i * HAND_VALUES..(i + 1) * HAND_VALUES];
            let b = &clip.hands[s][j * HAND_VALUES..(j + 1) * HAND_VALUES];
            if pa && pb {
                lerp(a, b, &mut out.hands[s]);
                out.hand_present[s].push(true);
            } else {
                let (p, v) = if t < 0.5 { (pa, a) } else { (pb, b) };
                out.hands[s].extend_from_slice(v);
                out.hand_present[s].push(p);
            }
        }
    }
    out
}

/// Speeds a clip up to at most `max_seconds` (round(max·fps) frames, fps kept).
fn cap_duration(clip: KeypointClip, max_seconds: f64) -> KeypointClip {
    let max_frames = (max_seconds * clip.fps).round().max(2.0) as usize;
    if clip.frames() <= max_frames || clip.frames() < 2 {
        return clip;
    }
    resample(&clip, max_frames)
}

/// Appends frames `[a, b)` of `src` to `dst`.
fn append(dst: &mut KeypointClip, src: &KeypointClip, a: usize, b: usize) {
    dst.body
        .extend_from_slice(&src.body[a * BODY_VALUES..b * BODY_VALUES]);
    for s in 0..2 {
        dst.hands[s].extend_from_slice(&src.hands[s][a * HAND_VALUES..b * HAND_VALUES]);
        dst.hand_present[s].extend_from_slice(&src.hand_present[s][a..b]);
    }
}

/// Trims a sign to its span (keeping the onset and offset when asked) and caps its duration.
fn process_sign(
    clip: &KeypointClip,
    span: (usize, usize),
    keep_onset: bool,
    keep_offset: bool,
    max_seconds: Option<f64>,
) -> KeypointClip {
    let n = clip.frames();
    let (mut first, mut last) = (span.0.min(n), span.1.min(n));
    if first >= last {
        (first, last) = (0, n);
    }
    let mut sign = clip.slice(first, last);
    if let Some(m) = max_seconds {
        sign = cap_duration(sign, m);
    }
    let mut out = clip.slice(0, 0);
    if keep_onset {
        append(&mut out, clip, 0, first);
    }
    append(&mut out, &sign, 0, sign.frames());
    if keep_offset {
        append(&mut out, clip, last, n);
    }
    out
}

/// The mean shoulder width of a clip.
fn mean_shoulder_width(clip: &KeypointClip) -> f64 {
    let n = clip.frames();
    (0..n).map(|f| clip.shoulder_width(f)).sum::<f64>() / n.max(1) as f64
}

/// Multiplies every coordinate by `factor`.
fn rescale(clip: &mut KeypointClip, factor: f64) {
    let [left, right] = &mut clip.hands;
    for v in clip
        .body
        .iter_mut()
        .chain(left.iter_mut())
        .chain(right.iter_mut())
    {
        *v *= factor;
    }
}

/// Seam points of every frame, normalised by the clip's mean shoulder midpoint and width:
/// shoulders, elbows, wrists, hips (always seen) and both hands' landmarks (seen when present).
fn seam_points(clip: &KeypointClip) -> Vec<Vec<Option<Vector3<f64>>>> {
    let n = clip.frames();
    let mid = (0..n)
        .map(|f| {
            0.5 * (clip.body_point(f, BodyPoint::LeftShoulder)
                + clip.body_point(f, BodyPoint::RightShoulder))
        })
        .sum::<Vector3<f64>>()
        / n.max(1) as f64;
    let width = mean_shoulder_width(clip).max(1e-9);
    (0..n)
        .map(|f| {
            let mut pts: Vec<Option<Vector3<f64>>> = BodyPoint::ALL[1..]
                .iter()
                .map(|&p| Some((clip.body_point(f, p) - mid) / width))
                .collect();
            for side in [Side::Left, Side::Right] {
                match clip.hand(f, side) {
                    Some(h) => {
                        pts.extend(h.iter().map(|p| Some((Vector3::from(*p) - mid) / width)))
                    }
                    None => pts.extend(std::iter::repeat_n(None, HAND_KEYPOINT_COUNT)),
                }
            }
            pts
        })
        .collect()
}

/// spoken-to-signed's `find_best_connection_point`: in the last window of `a` and the first of
/// `b`, the frame pair with the smallest RMS distance over the points seen in both (the first
/// on ties; the windows' first frames when no pair shares a point).
fn best_connection_point(
    a: &[Vec<Option<Vector3<f64>>>],
    b: &[Vec<Option<Vector3<f64>>>],
    fps: f64,
    window: f64,
) -> (usize, usize) {
    let (w1, w2) = connection_windows(a.len(), b.len(), fps, window);
    let start = a.len() - w1;
    let mut best = (start, 0, f64::INFINITY);
    for (i, ai) in a.iter().enumerate().skip(start) {
        for (j, bj) in b.iter().enumerate().take(w2) {
            let (mut sq, mut count) = (0.0, 0usize);
            for (x, y) in ai.iter().zip(bj) {
                if let (Some(x), Some(y)) = (x, y) {
                    sq += (x - y).norm_squared();
                    count += 1;
                }
            }
            if count == 0 {
                continue;
            }
            let d = (sq / count as f64).sqrt();
            if d < best.2 {
                best = (i, j, d);
            }
        }
    }
    (best.0, best.1)
}

/// Concatenates signs as spoken-to-signed does (module docs: normalise, trim, cap, seams, gaps,
/// smoothing, wrists). Returns the clip and each sign's frames in it.
fn stitch_keypoints(
    parts: Vec<Part>,
    options: &PoseStitchOptions,
) -> Result<(KeypointClip, Vec<(usize, usize)>), Error> {
    let Some(first) = parts.first() else {
        return Err(Error::InvalidClip {
            detail: "nothing to stitch".into(),
        });
    };
    let fps = first.clip.fps;
    let width = mean_shoulder_width(&first.clip);
    if !(fps.is_finite() && fps > 0.0 && width.is_finite() && width > 0.0) {
        return Err(Error::InvalidClip {
            detail: format!("the first sign has fps {fps} and shoulder width {width}"),
        });
    }
    let depth = parts.iter().all(|p| p.clip.depth);
    let last = parts.len() - 1;
    let stitch = &options.stitch;
    let mut processed = Vec::with_capacity(parts.len());
    for (k, p) in parts.into_iter().enumerate() {
        let Part {
            mut clip,
            mut span,
            cap,
        } = p;
        clip.validate().map_err(|e| Error::InvalidClip {
            detail: format!("sign {k}: {e}"),
        })?;
        if (clip.fps - fps).abs() > 1e-9 {
            let frames = ((clip.frames() as f64) * fps / clip.fps).round().max(2.0) as usize;
            let scale = frames as f64 / clip.frames() as f64;
            span = span.map(|(a, b)| {
                (
                    (a as f64 * scale).round() as usize,
                    (b as f64 * scale).round() as usize,
                )
            });
            clip = resample(&clip, frames);
            clip.fps = fps;
        }
        let w = mean_shoulder_width(&clip);
        if w > 0.0 && (w - width).abs() > 1e-9 * width {
            rescale(&mut clip, width / w);
        }
        if !depth {
            let [left, right] = &mut clip.hands;
            for p in clip
                .body
                .chunks_exact_mut(3)
                .chain(left.chunks_exact_mut(3))
                .chain(right.chunks_exact_mut(3))
            {
                p[0] = 0.0;
            }
            clip.depth = false;
        }
        let max = if cap { stitch.max_sign_seconds } else { None };
        let clip = if stitch.trim {
            let span = span.unwrap_or_else(|| active_span(&clip));
            process_sign(
                &clip,
                span,
                options.keep_rest_ends && k == 0,
                options.keep_rest_ends && k == last,
                max,
            )
        } else {
            match max {
                Some(m) => cap_duration(clip, m),
                None => clip,
            }
        };
        processed.push(clip);
    }
    if processed.len() == 1 {
        // spoken-to-signed returns a single pose as it is (no seams, no smoothing).
        let clip = processed.pop().expect("one sign");
        let n = clip.frames();
        return Ok((clip, vec![(0, n)]));
    }
    let points: Vec<_> = processed.iter().map(seam_points).collect();
    let mut ranges = Vec::with_capacity(processed.len());
    let mut start = 0;
    for k in 0..processed.len() {
        let len = processed[k].frames();
        let (end, next) = if k < last {
            best_connection_point(&points[k], &points[k + 1], fps, stitch.window)
        } else {
            (len, 0)
        };
        // spoken-to-signed keeps [start, end); keep at least one frame of a tiny sign.
        let end = end.max(start + 1).min(len);
        ranges.push((start.min(end - 1), end));
        start = next;
    }
    let gap = (stitch.gap_seconds * fps) as usize;
    let mut out = processed[0].slice(0, 0);
    out.text = None;
    out.depth = depth;
    let mut segments = Vec::with_capacity(processed.len());
    for (k, &(a, b)) in ranges.iter().enumerate() {
        let c = &processed[k];
        if k > 0 && gap > 0 {
            let prev = out.slice(out.frames() - 1, out.frames());
            let next = c.slice(a, a + 1);
            for g in 0..gap {
                let t = (g + 1) as f64 / (gap + 1) as f64;
                out.body.extend(
                    prev.body
                        .iter()
                        .zip(&next.body)
                        .map(|(x, y)| x + (y - x) * t),
                );
                for s in 0..2 {
                    let both = prev.hand_present[s][0] && next.hand_present[s][0];
                    if both {
                        out.hands[s].extend(
                            prev.hands[s]
                                .iter()
                                .zip(&next.hands[s])
                                .map(|(x, y)| x + (y - x) * t),
                        );
                    } else {
                        out.hands[s].extend(std::iter::repeat_n(0.0, HAND_VALUES));
                    }
                    out.hand_present[s].push(both);
                }
            }
        }
        let s0 = out.frames();
        append(&mut out, c, a, b);
        segments.push((s0, out.frames()));
    }
    if let Some(cutoff) = stitch.cutoff_hz {
        smooth(&mut out, cutoff, stitch.order);
        correct_wrists(&mut out);
    }
    Ok((out, segments))
}

/// Low-pass filters a value track in place (Butterworth `filtfilt`, or Savitzky–Golay (3, 1)
/// for short tracks, as spoken-to-signed's `pose_butterworth_filter`).
fn filter_track(x: &[f64], b: &[f64], a: &[f64]) -> Vec<f64> {
    if x.len() <= 3 * a.len().max(b.len()) {
        savgol_3_1(x)
    } else {
        filtfilt(b, a, x)
    }
}

/// Smooths the body points but the chin (a face landmark) over all frames, and each hand over
/// each run of frames in which it is present.
fn smooth(clip: &mut KeypointClip, cutoff_hz: f64, order: usize) {
    let n = clip.frames();
    if n < 3 {
        return;
    }
    let wn = (cutoff_hz / (clip.fps / 2.0)).clamp(1e-3, 0.99);
    let (b, a) = butter_lowpass(order, wn);
    for v in 3..BODY_VALUES {
        let col: Vec<f64> = (0..n).map(|f| clip.body[f * BODY_VALUES + v]).collect();
        for (f, y) in filter_track(&col, &b, &a).into_iter().enumerate() {
            clip.body[f * BODY_VALUES + v] = y;
        }
    }
    for s in 0..2 {
        let mut f = 0;
        while f < n {
            if !clip.hand_present[s][f] {
                f += 1;
                continue;
            }
            let run_start = f;
            while f < n && clip.hand_present[s][f] {
                f += 1;
            }
            for v in 0..HAND_VALUES {
                let col: Vec<f64> = (run_start..f)
                    .map(|g| clip.hands[s][g * HAND_VALUES + v])
                    .collect();
                for (k, y) in filter_track(&col, &b, &a).into_iter().enumerate() {
                    clip.hands[s][(run_start + k) * HAND_VALUES + v] = y;
                }
            }
        }
    }
}

/// Moves each present hand so that its wrist landmark is on the body's wrist.
fn correct_wrists(clip: &mut KeypointClip) {
    for side in [Side::Left, Side::Right] {
        let s = side.index();
        for f in 0..clip.frames() {
            if !clip.hand_present[s][f] {
                continue;
            }
            let wrist = clip.body_point(f, BodyPoint::wrist(side));
            let base = f * HAND_VALUES;
            let shift: Vec<f64> = (0..3).map(|c| wrist[c] - clip.hands[s][base + c]).collect();
            for p in clip.hands[s][base..base + HAND_VALUES].chunks_exact_mut(3) {
                for (v, d) in p.iter_mut().zip(&shift) {
                    *v += d;
                }
            }
        }
    }
}

/// spoken-to-signed's `hide_lowered_hands`: a hand whose wrist is below `threshold` of the
/// hip-to-shoulder height (median over the clip) is marked absent; shown runs shorter than
/// `min_show_seconds` are hidden too.
fn hide_idle_hands(clip: &mut KeypointClip, threshold: f64, min_show_seconds: f64) {
    let n = clip.frames();
    let min_show = (min_show_seconds * clip.fps).round() as usize;
    for side in [Side::Left, Side::Right] {
        let s = side.index();
        let mut torso: Vec<f64> = (0..n)
            .map(|f| {
                clip.body_point(f, BodyPoint::shoulder(side)).z
                    - clip.body_point(f, BodyPoint::hip(side)).z
            })
            .collect();
        torso.sort_by(f64::total_cmp);
        let median = match n {
            0 => continue,
            _ if n % 2 == 1 => torso[n / 2],
            _ => 0.5 * (torso[n / 2 - 1] + torso[n / 2]),
        };
        if median == 0.0 || !median.is_finite() {
            continue;
        }
        let mut shown: Vec<bool> = (0..n)
            .map(|f| {
                let rel = (clip.body_point(f, BodyPoint::wrist(side)).z
                    - clip.body_point(f, BodyPoint::hip(side)).z)
                    / median.abs();
                rel >= threshold
            })
            .collect();
        if min_show > 1 {
            let mut f = 0;
            while f < n {
                if !shown[f] {
                    f += 1;
                    continue;
                }
                let a = f;
                while f < n && shown[f] {
                    f += 1;
                }
                if f - a < min_show {
                    shown[a..f].fill(false);
                }
            }
        }
        for (f, show) in shown.into_iter().enumerate() {
            if !show && clip.hand_present[s][f] {
                clip.hand_present[s][f] = false;
                clip.hands[s][f * HAND_VALUES..(f + 1) * HAND_VALUES].fill(0.0);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use signbot::motion::keypoints::KeypointScale;

    /// A synthetic clip: shoulders at ±0.18 m, hips 0.5 m below, the right wrist at height
    /// `wrist_z(f)` (elbow at −0.25 m), the right hand present where `present(f)`.
    fn clip(
        frames: usize,
        wrist_z: impl Fn(usize) -> f64,
        present: impl Fn(usize) -> bool,
    ) -> KeypointClip {
        let mut body = Vec::new();
        let mut right = Vec::new();
        for f in 0..frames {
            let w = wrist_z(f);
            let pts = [
                [0.05, 0.0, 0.2],
                [0.0, 0.18, 0.0],
                [0.0, -0.18, 0.0],
                [0.0, 0.2, -0.25],
                [0.1, -0.2, -0.25],
                [0.0, 0.2, -0.5],
                [0.2, -0.15, w],
                [0.0, 0.1, -0.5],
                [0.0, -0.1, -0.5],
            ];
            body.extend(pts.iter().flatten());
            for k in 0..HAND_KEYPOINT_COUNT {
                if present(f) {
                    right.extend([0.2 + 0.003 * k as f64, -0.15, w + 0.004 * k as f64]);
                } else {
                    right.extend([0.0; 3]);
                }
            }
        }
        KeypointClip {
            fps: 25.0,
            body,
            hands: [vec![0.0; frames * HAND_VALUES], right],
            hand_present: [vec![false; frames], (0..frames).map(present).collect()],
            scale: KeypointScale::Metric,
            depth: true,
            text: None,
        }
    }

    fn write_index(dir: &Path, text: &str) {
        std::fs::create_dir_all(dir).unwrap();
        std::fs::write(dir.join("index.csv"), text).unwrap();
    }

    fn temp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!(
            "signbot-pose-dictionary-{}-{name}",
            std::process::id()
        ));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    const HEADER: &str = "path,spoken_language,signed_language,start,end,words,glosses,priority\n";

    #[test]
    fn malformed_rows_name_their_line() {
        let dir = temp("malformed");
        write_index(
            &dir,
            &format!("{HEADER}a.pose,en,ase,0,100,A,A,0\n\nb.pose,en,ase,zero,100,B,B,0\n"),
        );
        let e = PoseDictionary::open(&dir, "ase", "en")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 4") && e.contains("start \"zero\""), "{e}");
        write_index(&dir, &format!("{HEADER}a.pose,en,ase,0,100\n"));
        let e = PoseDictionary::open(&dir, "ase", "en")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 2") && e.contains("5 field(s)"), "{e}");
        write_index(&dir, &format!("{HEADER}../a.pose,en,ase,0,100,A,A,0\n"));
        let e = PoseDictionary::open(&dir, "ase", "en")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("line 2") && e.contains("inside the folder"),
            "{e}"
        );
        write_index(&dir, "path,words\na.pose,A\n");
        let e = PoseDictionary::open(&dir, "ase", "en")
            .unwrap_err()
            .to_string();
        assert!(e.contains("line 1") && e.contains("spoken_language"), "{e}");
        std::fs::remove_file(dir.join("index.csv")).unwrap();
        let e = PoseDictionary::open(&dir, "ase", "en")
            .unwrap_err()
            .to_string();
        assert!(e.contains("index.csv") && e.contains("cannot read"), "{e}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn unknown_pair_lists_the_pairs_and_letters_are_found() {
        let dir = temp("pairs");
        write_index(
            &dir,
            &format!(
                "{HEADER}a.pose,en,ase,0,100,A,A,0\nsch.pose,de,gsg,0,0,SCH,SCH,0\n\
                 s.pose,de,gsg,0,0,S,S,0\nc.pose,de,gsg,0,0,C,C,0\nh.pose,de,gsg,0,0,H,H,0\n\
                 hello.pose,en,ase,0,0,hello,HELLO,1\nhello2.pose,en,ase,0,0,Hello,HELLO,0\n"
            ),
        );
        match PoseDictionary::open(&dir, "bfi", "en").unwrap_err() {
            Error::LanguagePair { available, .. } => {
                assert_eq!(available, ["ase/en", "gsg/de"]);
            }
            e => panic!("{e}"),
        }
        let d = PoseDictionary::open(&dir, "gsg", "de").unwrap();
        assert_eq!(d.letters()[0], "sch");
        let glosses = |w: &str| -> Vec<String> {
            d.spell(w)
                .unwrap()
                .iter()
                .map(|e| e.gloss.clone())
                .collect()
        };
        assert_eq!(glosses("Schsch"), ["SCH", "SCH"]);
        assert_eq!(glosses("chs"), ["C", "H", "S"]);
        match d.spell("Schaf").unwrap_err() {
            Error::MissingLetters { word, letters, .. } => {
                assert_eq!(word, "Schaf");
                assert_eq!(letters, ["a", "f"]);
            }
            e => panic!("{e}"),
        }
        // A words entry (priority first) and the glosses index with the lemma.
        let d = PoseDictionary::open(&dir, "ase", "en").unwrap();
        assert_eq!(d.letters(), ["a"]);
        assert_eq!(
            d.lookup("hello", "hello").unwrap().path,
            Path::new("hello2.pose")
        );
        assert_eq!(d.lookup("hellos", "hello").unwrap().gloss, "HELLO");
        assert!(d.lookup("bye", "bye").is_none());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn active_span_keeps_the_raised_and_seen_frames() {
        // Raised in frames 10..20, seen in 8..30.
        let c = clip(
            40,
            |f| if (10..20).contains(&f) { 0.0 } else { -0.5 },
            |f| (8..30).contains(&f),
        );
        assert_eq!(active_span(&c), (8, 25));
        // Never raised: the whole clip.
        let c = clip(12, |_| -0.5, |_| true);
        assert_eq!(active_span(&c), (0, 12));
    }

    #[test]
    fn resample_interpolates_and_keeps_presence() {
        let c = clip(5, |f| f as f64 * 0.1, |f| f != 2);
        let r = resample(&c, 9);
        assert_eq!(r.frames(), 9);
        assert!((r.body_point(1, BodyPoint::RightWrist).z - 0.05).abs() < 1e-12);
        assert!(r.hand_present[1][1]);
        // Between frames 1 and 2 (absent): the nearer state.
        assert!(r.hand_present[1][2] && !r.hand_present[1][3] && !r.hand_present[1][4]);
        r.validate().unwrap();
    }

    #[test]
    fn stitching_trims_cuts_seams_and_smooths() {
        let options = PoseStitchOptions::default();
        let raised = |f: usize| if (5..25).contains(&f) { 0.0 } else { -0.5 };
        let parts: Vec<Part> = (0..3)
            .map(|_| Part {
                clip: clip(30, raised, |_| true),
                span: None,
                cap: true,
            })
            .collect();
        let (out, segments) = stitch_keypoints(parts, &options).unwrap();
        out.validate().unwrap();
        // Each part trimmed to 0..30 (raised 5..25 ± 5), capped to 20 frames; seams cut at most
        // one 6-frame window on each side; one gap frame per seam.
        let n = out.frames();
        assert!((3 * 20 - 2 * 12..=3 * 20 + 2).contains(&n), "{n}");
        assert_eq!(segments.len(), 3);
        assert_eq!(segments[2].1, n);
        // Hands sit on the body's wrists after smoothing.
        for f in 0..n {
            let h = out.hand(f, Side::Right).unwrap();
            let w = out.body_point(f, BodyPoint::RightWrist);
            assert!((Vector3::from(h[0]) - w).norm() < 1e-9);
        }
        // A single part is returned trimmed, unsmoothed.
        let one = vec![Part {
            clip: clip(
                40,
                |f| if (15..25).contains(&f) { 0.0 } else { -0.5 },
                |_| true,
            ),
            span: None,
            cap: false,
        }];
        let (out, _) = stitch_keypoints(one, &options).unwrap();
        assert_eq!(out.frames(), 20);
    }

    #[test]
    fn idle_hands_are_hidden() {
        // The wrist at the hip (idle) in frames 0..10, raised after; a 2-frame blip at 3..5.
        let mut c = clip(
            30,
            |f| {
                if f >= 10 || (3..5).contains(&f) {
                    0.0
                } else {
                    -0.5
                }
            },
            |_| true,
        );
        hide_idle_hands(&mut c, 0.15, 0.2);
        assert!((0..10).all(|f| !c.hand_present[1][f]));
        assert!((10..30).all(|f| c.hand_present[1][f]));
    }
}
