//! [`DictionaryGenerator`]: user-supplied word clips stitched like the lexicon's signs.
//!
//! # Folder and index format
//! A folder holds the clips and an index, `index.csv` by default: UTF-8 CSV, one clip per line,
//! `#` starts a comment line, fields may be quoted (`"thank you"`). With a header line naming
//! the columns (any order; `word` and `file` required):
//!
//! ```text
//! word,file,start,end,segment_start,segment_end,gloss,priority
//! hello,hello.json,,,,,HELLO,0
//! thank you,thanks.sbm,0,1800,300,1500,THANK-YOU,0
//! milk,milk.npz,,,,,,1
//! ```
//!
//! or without a header, positional `word,file[,start,end]`. `file` is relative to the folder and
//! read with [`signbot::motion::io::read_clip`] (signbot JSON/binary, AMASS `.npz`, SignAvatars
//! `.pkl`). `start`/`end` \[ms\] cut the clip (`end` ≤ 0 or empty: to its end), as
//! spoken-to-signed's lexicon rows do: start frame ⌊start / (1000/fps)⌋, end frame
//! ⌊end / (1000/fps)⌋. `segment_start`/`segment_end` \[ms\] give the signing span used for
//! trimming (else the elbow heuristic finds it). `gloss` (default: the word upper-cased) is a
//! second key, `priority` (default 0, lower first) orders rows of the same word.
//!
//! Lookup is the lexicon generator's ([`super`]): phrases, words, glosses, gloss candidates, then
//! fingerspelling with the dictionary's own one-letter rows, else the built-in manual alphabet
//! (synthesized, only for flat-hand clips: the two hand conventions cannot be stitched).
//! A missing folder, index or clip file is an error naming it (files are checked when the index
//! is opened and read when first needed).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use signbot::cerebral::{CerebralError, Generator};
use signbot::motion::skeleton::HumanSkeleton;
use signbot::motion::SmplxClip;

use super::csv::split_fields;
use super::{candidates, spelled_word, SignBank};
use crate::error::Error;
use crate::gloss::gloss;
use crate::synth::stitch::{slice, stitch, StitchOptions, StitchSign};

/// One row of the index.
#[derive(Debug, Clone, PartialEq)]
pub struct DictionaryEntry {
    /// The word or phrase (lower case).
    pub word: String,
    /// Its gloss (upper case).
    pub gloss: String,
    /// The clip file (absolute, or relative to the working folder).
    pub file: PathBuf,
    /// Start of the sign in the file \[ms\].
    pub start_ms: f64,
    /// End \[ms\] (≤ 0: the end of the file).
    pub end_ms: f64,
    /// The signing span \[ms\], when given.
    pub segment_ms: Option<(f64, f64)>,
    /// Lower is preferred.
    pub priority: i64,
    /// Line of the index (1-based).
    pub line: usize,
}

/// Text → motion from a folder of word clips. The folder and index format are described at the
/// top of `cerebral/src/generate/dictionary.rs`.
///
/// # Example
/// ```no_run
/// use signbot::cerebral::Generator;
/// use signbot_cerebral::generate::DictionaryGenerator;
///
/// let mut generator = DictionaryGenerator::open("my_signs/").unwrap();
/// let clip = generator.generate("hello, thank you").unwrap();
/// println!("{} frames", clip.frames());
/// ```
#[derive(Debug)]
pub struct DictionaryGenerator {
    folder: PathBuf,
    entries: Vec<DictionaryEntry>,
    words: HashMap<String, Vec<usize>>,
    glosses: HashMap<String, Vec<usize>>,
    max_phrase_words: usize,
    skeleton: HumanSkeleton,
    options: StitchOptions,
    fingerspelling: Option<Arc<SignBank>>,
    cache: HashMap<usize, SmplxClip>,
}

impl DictionaryGenerator {
    /// The default index file name.
    pub const INDEX_FILE: &'static str = "index.csv";

    /// Opens a folder with its `index.csv`.
    pub fn open(folder: impl AsRef<Path>) -> Result<Self, Error> {
        let folder = folder.as_ref();
        Self::with_index(folder, folder.join(Self::INDEX_FILE))
    }

    /// Opens a folder with an index file elsewhere.
    pub fn with_index(folder: impl AsRef<Path>, index: impl AsRef<Path>) -> Result<Self, Error> {
        let folder = folder.as_ref().to_path_buf();
        let index = index.as_ref();
        if !folder.is_dir() {
            return Err(Error::Dictionary {
                path: folder,
                detail: "no such folder".into(),
            });
        }
        let text = std::fs::read_to_string(index).map_err(|e| Error::Dictionary {
            path: index.to_path_buf(),
            detail: format!("cannot read the index: {e}"),
        })?;
        let err = |line: usize, detail: String| Error::Dictionary {
            path: index.to_path_buf(),
            detail: format!("line {line}: {detail}"),
        };
        let mut columns: Option<HashMap<String, usize>> = None;
        let mut entries = Vec::new();
        let mut first = true;
        for (i, raw) in text.lines().enumerate() {
            let line = i + 1;
            let trimmed = raw.trim();
            if trimmed.is_empty() || trimmed.starts_with('#') {
                continue;
            }
            // An unterminated quote ends the line (the field runs to its end), as before.
            let fields: Vec<String> = split_fields(trimmed)
                .0
                .into_iter()
                .map(|f| f.trim().to_owned())
                .collect();
            if first {
                first = false;
                let lower: Vec<String> = fields.iter().map(|f| f.to_lowercase()).collect();
                if lower.iter().any(|f| f == "word") && lower.iter().any(|f| f == "file") {
                    columns = Some(lower.into_iter().enumerate().map(|(k, f)| (f, k)).collect());
                    continue;
                }
            }
            let get = |name: &str, pos: usize| -> Option<&str> {
                let k = match &columns {
                    Some(c) => *c.get(name)?,
                    None => pos,
                };
                fields.get(k).map(String::as_str).filter(|s| !s.is_empty())
            };
            let number = |name: &str, pos: usize| -> Result<Option<f64>, Error> {
                get(name, pos)
                    .map(|v| {
                        v.parse::<f64>()
                            .ok()
                            .filter(|x| x.is_finite())
                            .ok_or_else(|| err(line, format!("{name} {v:?} is not a number")))
                    })
                    .transpose()
            };
            let word = get("word", 0).ok_or_else(|| err(line, "no word".into()))?;
            let file = get("file", 1).ok_or_else(|| err(line, "no file".into()))?;
            let path = folder.join(file);
            if !path.is_file() {
                return Err(Error::Dictionary {
                    path,
                    detail: format!("clip file of index line {line} does not exist"),
                });
            }
            let start_ms = number("start", 2)?.unwrap_or(0.0);
            let end_ms = number("end", 3)?.unwrap_or(0.0);
            if start_ms < 0.0 || (end_ms > 0.0 && end_ms <= start_ms) {
                return Err(err(line, format!("start {start_ms} ms, end {end_ms} ms")));
            }
            let segment_ms = match (number("segment_start", 99)?, number("segment_end", 99)?) {
                (Some(a), Some(b)) if b > a => Some((a, b)),
                (None, None) => None,
                (a, b) => return Err(err(line, format!("segment {a:?}..{b:?} ms"))),
            };
            let priority = match get("priority", 99) {
                Some(p) => p
                    .parse::<i64>()
                    .map_err(|_| err(line, format!("priority {p:?} is not an integer")))?,
                None => 0,
            };
            let word = crate::lexicon::normalize(word);
            let gloss =
                get("gloss", 99).map_or_else(|| word.to_uppercase(), |g| g.trim().to_uppercase());
            entries.push(DictionaryEntry {
                word,
                gloss,
                file: path,
                start_ms,
                end_ms,
                segment_ms,
                priority,
                line,
            });
        }
        if entries.is_empty() {
            return Err(Error::Dictionary {
                path: index.to_path_buf(),
                detail: "the index has no entries".into(),
            });
        }
        let mut words: HashMap<String, Vec<usize>> = HashMap::new();
        let mut glosses: HashMap<String, Vec<usize>> = HashMap::new();
        let mut max_phrase_words = 1;
        for (k, e) in entries.iter().enumerate() {
            max_phrase_words = max_phrase_words.max(e.word.split(' ').count());
            words.entry(e.word.clone()).or_default().push(k);
            glosses.entry(e.gloss.to_lowercase()).or_default().push(k);
        }
        for rows in words.values_mut().chain(glosses.values_mut()) {
            rows.sort_by_key(|&k| entries[k].priority);
        }
        Ok(Self {
            folder,
            entries,
            words,
            glosses,
            max_phrase_words,
            skeleton: HumanSkeleton::default(),
            options: StitchOptions::default(),
            fingerspelling: None,
            cache: HashMap::new(),
        })
    }

    /// The skeleton the clips are evaluated on for trimming and seams (default: the built-in
    /// adult; give the SMPL-X model's joints and hand mean for mean-relative clips).
    pub fn with_skeleton(mut self, skeleton: HumanSkeleton) -> Self {
        self.skeleton = skeleton;
        self
    }

    /// Fingerspelling with a sign bank's manual alphabet for words the dictionary has no row
    /// (or letters) for.
    pub fn with_fingerspelling(mut self, bank: Option<Arc<SignBank>>) -> Self {
        self.fingerspelling = bank;
        self
    }

    /// Other stitching options.
    pub fn with_stitch_options(mut self, options: StitchOptions) -> Self {
        self.options = options;
        self
    }

    /// The folder.
    pub fn folder(&self) -> &Path {
        &self.folder
    }

    /// The index rows.
    pub fn entries(&self) -> &[DictionaryEntry] {
        &self.entries
    }

    fn pick(&self, rows: &[usize], query: &str) -> usize {
        rows.iter()
            .copied()
            .find(|&k| {
                self.entries[k].word == query
                    && self.entries[k].priority == self.entries[rows[0]].priority
            })
            .unwrap_or(rows[0])
    }

    /// The row for a word (lower case) and its lemma, in spoken-to-signed's lookup order.
    pub fn lookup(&self, word: &str, lemma: &str) -> Option<&DictionaryEntry> {
        if let Some(rows) = self.words.get(word) {
            return Some(&self.entries[self.pick(rows, word)]);
        }
        if let Some(rows) = self.glosses.get(word) {
            return Some(&self.entries[self.pick(rows, word)]);
        }
        for c in candidates(lemma) {
            if let Some(rows) = self.glosses.get(&c).or_else(|| self.words.get(&c)) {
                return Some(&self.entries[self.pick(rows, &c)]);
            }
        }
        None
    }

    /// The clip of a row, cut to `start`/`end`, with its signing span.
    pub fn clip(&mut self, entry: usize) -> Result<(SmplxClip, Option<(usize, usize)>), Error> {
        let e = self.entries[entry].clone();
        if let std::collections::hash_map::Entry::Vacant(slot) = self.cache.entry(entry) {
            let clip =
                signbot::motion::io::read_clip(&e.file).map_err(|err| Error::Dictionary {
                    path: e.file.clone(),
                    detail: err.to_string(),
                })?;
            slot.insert(clip);
        }
        let clip = &self.cache[&entry];
        let frame_ms = 1000.0 / clip.fps;
        let n = clip.frames();
        let start = ((e.start_ms / frame_ms).floor() as usize).min(n.saturating_sub(1));
        let end = if e.end_ms > 0.0 {
            ((e.end_ms / frame_ms).floor() as usize).clamp(start + 1, n)
        } else {
            n
        };
        let mut cut = slice(clip, start, end);
        cut.text = Some(e.word.clone());
        let span = e.segment_ms.and_then(|(a, b)| {
            let a = ((a / frame_ms).floor() as usize)
                .saturating_sub(start)
                .min(cut.frames());
            let b = ((b / frame_ms).floor() as usize)
                .saturating_sub(start)
                .min(cut.frames());
            (b > a && (a, b) != (0, cut.frames())).then_some((a, b))
        });
        Ok((cut, span))
    }

    fn letter_row(&self, key: &str) -> Option<usize> {
        self.words.get(key).map(|rows| self.pick(rows, key))
    }

    /// Signs a text (see the module docs); the stitched clip is labelled with the text.
    pub fn generate_clip(&mut self, text: &str) -> Result<SmplxClip, Error> {
        let tokens: Vec<_> = gloss(text)
            .into_iter()
            .filter(|t| !t.is_punctuation())
            .collect();
        let mut parts: Vec<StitchSign> = Vec::new();
        let mut i = 0;
        'tokens: while i < tokens.len() {
            for len in (2..=self.max_phrase_words.min(tokens.len() - i)).rev() {
                let phrase = tokens[i..i + len]
                    .iter()
                    .map(|t| t.word.as_str())
                    .collect::<Vec<_>>()
                    .join(" ");
                if let Some(rows) = self.words.get(&phrase) {
                    let k = self.pick(rows, &phrase);
                    let (clip, span) = self.clip(k)?;
                    parts.push(StitchSign {
                        clip,
                        span,
                        cap: true,
                    });
                    i += len;
                    continue 'tokens;
                }
            }
            let t = &tokens[i];
            i += 1;
            if let Some(e) = self.lookup(&t.word, &t.gloss) {
                let k = e.line;
                let idx = self
                    .entries
                    .iter()
                    .position(|x| x.line == k)
                    .expect("an entry");
                let (clip, span) = self.clip(idx)?;
                parts.push(StitchSign {
                    clip,
                    span,
                    cap: true,
                });
                continue;
            }
            // Fingerspelling: the dictionary's own letters, else the bank's alphabet.
            let chars: Vec<String> = t.word.chars().map(|c| c.to_string()).collect();
            if chars.iter().all(|c| self.letter_row(c).is_some()) {
                let mut letters = Vec::new();
                for (k, c) in chars.iter().enumerate() {
                    let row = self.letter_row(c).expect("checked");
                    let (clip, span) = self.clip(row)?;
                    let mut s = StitchSign {
                        clip,
                        span,
                        cap: true,
                    };
                    if k + 1 == chars.len() {
                        let n = s.clip.frames();
                        s.clip = crate::synth::stitch::resample(&s.clip, 2 * n);
                        s.span = s.span.map(|(a, b)| (2 * a, 2 * b));
                    }
                    letters.push(s);
                }
                let word = stitch(&letters, &self.skeleton, &self.options)?;
                parts.push(StitchSign {
                    clip: word.clip,
                    span: None,
                    cap: false,
                });
                continue;
            }
            if let Some(bank) = &self.fingerspelling {
                if let Some(units) = super::spell(bank.lexicon(), &t.word) {
                    let word = spelled_word(bank, &units, &self.options)?;
                    if parts
                        .first()
                        .is_none_or(|p| p.clip.flat_hand_mean == word.clip.flat_hand_mean)
                    {
                        parts.push(word);
                    }
                }
            }
        }
        if parts.is_empty() {
            return Err(Error::NothingToSign { text: text.into() });
        }
        let mut stitched = stitch(&parts, &self.skeleton, &self.options)?;
        stitched.clip.text = Some(text.trim().to_owned());
        Ok(stitched.clip)
    }
}

impl Generator for DictionaryGenerator {
    fn generate(&mut self, text: &str) -> Result<SmplxClip, CerebralError> {
        Ok(self.generate_clip(text)?)
    }
}
