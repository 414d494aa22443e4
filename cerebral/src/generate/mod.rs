//! Generators (text → SMPL-X sign motion, the [`signbot::cerebral::Generator`] trait):
//!
//! - [`LexiconGenerator`]: the built-in lexicon, synthesized ([`crate::synth`]) and stitched
//!   ([`crate::synth::stitch`]); words without a sign are fingerspelled.
//! - [`DictionaryGenerator`]: user-supplied word clips from a folder with an index file, stitched
//!   the same way.
//! - **Learned generators** (the paper's SOKE: VQ-VAE motion tokenizer + multilingual LM, or any
//!   model) plug in through the same trait: implement `Generator::generate(&mut self, text)` to
//!   return an [`SmplxClip`] and put it in a [`signbot::cerebral::Cerebral`] (or export it with
//!   `signbot::export_cerebral!`). None ships here: SOKE's language-model weights are not
//!   released (only its tokenizer is), and a generator that pretended would not be one.
//!
//! # Lookup (spoken-to-signed's order)
//! Each token of the glosser ([`crate::gloss`]) is looked up, first hit wins: (0) the longest
//! run of tokens that is a multi-word entry (`thank you`, `how much`; an extension: the
//! dictionary pipeline has none); (1) the words index with the word; (2) the glosses index with
//! the word; (3) the glosses index, then the words index, with each candidate of the lemma (the
//! lemma; stripped and lower-cased; with `+`, `--` and a trailing `-ix` removed; its letters
//! only); (4) fingerspelling. A token that cannot be spelled either is skipped ("unmatched"), as
//! in spoken-to-signed; punctuation is skipped. (Its language backup step does not apply: one
//! lexicon has one language.)
//!
//! # Fingerspelling
//! The alphabet's keys are tried longest first; a word is spelled by finding the first key that
//! occurs in it, spelling what comes before, the key, then what follows. Digits without a key
//! are signed with the lexicon's number signs. A doubled letter (`ll`) is signed once with a
//! short slide towards the dominant side; the last letter is stretched ×2 (spoken-to-signed);
//! the first letter is held 0.45 s longer (a deviation: the sentence's seam search may cut up to
//! 0.3 s into a sign, which would otherwise cut a word's first letter away, as sign.mt users
//! report of its fingerspelling);
//! the letters are stitched with the full pipeline, and the spelled word then enters the
//! sentence as one sign (not capped again).

mod csv;
mod dictionary;
pub mod pose_dictionary;

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use signbot::cerebral::{CerebralError, Generator};
use signbot::motion::SmplxClip;

pub use dictionary::{DictionaryEntry, DictionaryGenerator};

use crate::error::Error;
use crate::gloss::{gloss, Token};
use crate::lexicon::{Lexicon, Motion, Offset, Segment, Sign, SignKind, Target};
use crate::synth::stitch::{resample, stitch, StitchOptions, StitchSign, Stitched};
use crate::synth::{SignClip, SynthOptions, Synthesizer};

/// What a token became.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum PlanKind {
    /// A sign of the lexicon (its gloss).
    Sign(String),
    /// Fingerspelled: the units (letter keys, or glosses of number signs for digits).
    Spelled(Vec<String>),
    /// Neither signed nor spelled (skipped).
    Unmatched,
}

/// One planned token (or phrase).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Planned {
    /// The text of the token or phrase (lower case).
    pub text: String,
    /// What it became.
    pub kind: PlanKind,
}

/// Synthesized signs of a lexicon, made once and shared (by a generator and a translator).
#[derive(Debug)]
pub struct SignBank {
    synth: Synthesizer,
    cache: Mutex<HashMap<String, Arc<SignClip>>>,
}

/// The slide of a doubled fingerspelled letter \[m\] and its duration \[s\].
const DOUBLE_SLIDE: f64 = 0.06;
const DOUBLE_SLIDE_SECONDS: f64 = 0.15;
/// The extra hold of a word's first letter \[s\] (the stitcher's seam window).
const WORD_INITIAL_HOLD: f64 = 0.45;

impl SignBank {
    /// A bank over a synthesizer.
    pub fn new(synth: Synthesizer) -> Self {
        Self {
            synth,
            cache: Mutex::new(HashMap::new()),
        }
    }

    /// The built-in lexicon on the built-in skeleton with the default options.
    pub fn builtin() -> Result<Self, Error> {
        Ok(Self::new(Synthesizer::new(
            Lexicon::builtin(),
            Default::default(),
            SynthOptions::default(),
        )?))
    }

    /// The synthesizer.
    pub fn synthesizer(&self) -> &Synthesizer {
        &self.synth
    }

    /// The lexicon.
    pub fn lexicon(&self) -> &Arc<Lexicon> {
        self.synth.lexicon()
    }

    fn cached(
        &self,
        key: &str,
        make: impl FnOnce() -> Result<SignClip, Error>,
    ) -> Result<Arc<SignClip>, Error> {
        let mut cache = self.cache.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(c) = cache.get(key) {
            return Ok(c.clone());
        }
        let c = Arc::new(make()?);
        cache.insert(key.to_owned(), c.clone());
        Ok(c)
    }

    /// The synthesized sign of a gloss.
    pub fn sign(&self, gloss: &str) -> Result<Arc<SignClip>, Error> {
        let sign = self
            .lexicon()
            .lookup_gloss(gloss)
            .ok_or_else(|| Error::InvalidOption {
                option: "gloss",
                detail: format!("no sign {gloss:?} in the lexicon"),
            })?
            .clone();
        self.cached(&sign.gloss.clone(), || self.synth.synthesize(&sign))
    }

    /// A letter that starts a spelled word: held 0.45 s longer (more than the seam window of 0.3 s), so that
    /// the sentence seam, which may cut up to 0.3 s into a sign, cannot cut the letter away.
    pub fn word_initial(&self, gloss: &str, doubled: bool) -> Result<Arc<SignClip>, Error> {
        let sign = self
            .lexicon()
            .lookup_gloss(gloss)
            .ok_or_else(|| Error::InvalidOption {
                option: "gloss",
                detail: format!("no sign {gloss:?} in the lexicon"),
            })?
            .clone();
        let mut sign = if doubled { doubled_sign(&sign) } else { sign };
        sign.hold_start += WORD_INITIAL_HOLD;
        self.cached(&format!("^{}", sign.gloss), || self.synth.synthesize(&sign))
    }

    /// The doubled form of a letter (`ll`): the letter with a short slide towards the dominant
    /// side (letters that move already make their movement twice).
    pub fn doubled(&self, gloss: &str) -> Result<Arc<SignClip>, Error> {
        let sign = self
            .lexicon()
            .lookup_gloss(gloss)
            .ok_or_else(|| Error::InvalidOption {
                option: "gloss",
                detail: format!("no sign {gloss:?} in the lexicon"),
            })?
            .clone();
        self.cached(&format!("{}+{}", sign.gloss, sign.gloss), || {
            self.synth.synthesize(&doubled_sign(&sign))
        })
    }
}

/// The doubled form of a letter sign.
pub fn doubled_sign(sign: &Sign) -> Sign {
    let mut s = sign.clone();
    s.gloss = format!("{}+{}", sign.gloss, sign.gloss);
    if s.movement.is_empty() {
        s.movement.push(Segment {
            motion: Motion::Straight {
                target: Target::By(Offset {
                    ipsi: DOUBLE_SLIDE,
                    up: 0.0,
                    forward: 0.0,
                }),
            },
            duration: DOUBLE_SLIDE_SECONDS,
            handshape: None,
            palm: None,
            fingers: None,
        });
    } else {
        s.repeat = 2;
    }
    s
}

/// The gloss candidates of a lemma, most conservative first (spoken-to-signed's order).
pub(crate) fn candidates(g: &str) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let mut push = |c: String| {
        if !c.is_empty() && !out.contains(&c) {
            out.push(c);
        }
    };
    push(g.to_owned());
    let s = g.trim().to_lowercase();
    push(s.clone());
    let mut t = s.replace('+', "").replace("--", "");
    if let Some(stem) = t.strip_suffix("-ix") {
        t = stem.to_owned();
    }
    push(t.clone());
    let inner = t.trim_matches(|c: char| !c.is_alphanumeric());
    if !inner.is_empty() && inner.chars().all(|c| c.is_ascii_digit()) {
        push(inner.to_owned());
    } else {
        push(t.chars().filter(|c| c.is_alphabetic()).collect());
    }
    out
}

/// Spells a word with a lexicon's alphabet (keys longest first; digits by number signs).
pub(crate) fn spell(lexicon: &Lexicon, word: &str) -> Option<Vec<String>> {
    fn rec(lexicon: &Lexicon, keys: &[&str], w: &str, out: &mut Vec<String>) -> bool {
        if w.is_empty() {
            return true;
        }
        for key in keys {
            if let Some(pos) = w.find(key) {
                return rec(lexicon, keys, &w[..pos], out) && {
                    out.push((*key).to_owned());
                    rec(lexicon, keys, &w[pos + key.len()..], out)
                };
            }
        }
        // A digit with no key: the number sign.
        let c = w.chars().next().expect("non-empty");
        if c.is_ascii_digit() {
            if let Some(sign) = lexicon.lookup_word(&c.to_string()) {
                out.push(sign.gloss.clone());
                return rec(lexicon, keys, &w[c.len_utf8()..], out);
            }
        }
        false
    }
    let keys = lexicon.letter_keys();
    let mut out = Vec::new();
    rec(lexicon, &keys, word, &mut out).then_some(out)
}

/// Plans a text against a lexicon (see the module docs).
pub fn plan(lexicon: &Lexicon, text: &str) -> Vec<Planned> {
    let tokens: Vec<Token> = gloss(text)
        .into_iter()
        .filter(|t| !t.is_punctuation())
        .collect();
    let mut out = Vec::new();
    let mut i = 0;
    'tokens: while i < tokens.len() {
        let max = lexicon.max_phrase_words().min(tokens.len() - i);
        for len in (2..=max).rev() {
            let phrase = tokens[i..i + len]
                .iter()
                .map(|t| t.word.as_str())
                .collect::<Vec<_>>()
                .join(" ");
            if let Some(sign) = lexicon.lookup_word(&phrase) {
                out.push(Planned {
                    text: phrase,
                    kind: PlanKind::Sign(sign.gloss.clone()),
                });
                i += len;
                continue 'tokens;
            }
        }
        let t = &tokens[i];
        i += 1;
        let lexical_gloss = |g: &str| {
            lexicon
                .lookup_gloss(g)
                .filter(|s| s.kind == SignKind::Lexical)
                .map(|s| s.gloss.clone())
        };
        let mut found = lexicon
            .lookup_word(&t.word)
            .map(|s| s.gloss.clone())
            .or_else(|| lexical_gloss(&t.word));
        if found.is_none() {
            for c in candidates(&t.gloss) {
                found =
                    lexical_gloss(&c).or_else(|| lexicon.lookup_word(&c).map(|s| s.gloss.clone()));
                if found.is_some() {
                    break;
                }
            }
        }
        let kind = match found {
            Some(g) => PlanKind::Sign(g),
            None => match spell(lexicon, &t.word) {
                Some(units) => PlanKind::Spelled(units),
                None => PlanKind::Unmatched,
            },
        };
        out.push(Planned {
            text: t.word.clone(),
            kind,
        });
    }
    out
}

/// The [`StitchSign`] of a synthesized sign.
fn stitch_sign(c: &SignClip, cap: bool) -> StitchSign {
    StitchSign {
        clip: c.clip.clone(),
        span: Some(c.span),
        cap,
    }
}

/// Stretches a sign clip ×`factor` in time (resampled, fps kept), its span scaled with it.
fn stretch(c: &SignClip, factor: f64) -> StitchSign {
    let n = c.clip.frames();
    let m = ((n as f64) * factor).round() as usize;
    let scale = if n > 1 {
        (m - 1) as f64 / (n - 1) as f64
    } else {
        1.0
    };
    StitchSign {
        clip: resample(&c.clip, m),
        span: Some((
            (c.span.0 as f64 * scale).round() as usize,
            (c.span.1 as f64 * scale).round() as usize,
        )),
        cap: true,
    }
}

/// The fingerspelled word as one sign: letters stitched, its span from the first letter's span
/// start to the last letter's span end.
pub(crate) fn spelled_word(
    bank: &SignBank,
    units: &[String],
    options: &StitchOptions,
) -> Result<StitchSign, Error> {
    let lexicon = bank.lexicon();
    // Merge doubled letters.
    let mut merged: Vec<(String, bool)> = Vec::new();
    for u in units {
        match merged.last_mut() {
            Some((prev, doubled)) if prev == u && !*doubled && lexicon.letter(u).is_some() => {
                *doubled = true;
            }
            _ => merged.push((u.clone(), false)),
        }
    }
    let mut parts = Vec::with_capacity(merged.len());
    for (k, (u, doubled)) in merged.iter().enumerate() {
        let gloss = match lexicon.letter(u) {
            Some(s) => s.gloss.clone(),
            None => u.clone(),
        };
        let clip = if k == 0 && lexicon.letter(u).is_some() {
            bank.word_initial(&gloss, *doubled)?
        } else if *doubled {
            bank.doubled(&gloss)?
        } else {
            bank.sign(&gloss)?
        };
        if k + 1 == merged.len() {
            parts.push(stretch(&clip, 2.0));
        } else {
            parts.push(stitch_sign(&clip, true));
        }
    }
    let first_onset = parts[0].span.map_or(0, |s| s.0);
    let last = parts.last().expect("a spelled word has a letter");
    let last_offset = last.clip.frames() - last.span.map_or(last.clip.frames(), |s| s.1);
    let stitched = stitch(&parts, bank.synthesizer().skeleton(), options)?;
    let n = stitched.clip.frames();
    let span = (
        first_onset.min(n.saturating_sub(1)),
        n.saturating_sub(last_offset).max(first_onset + 1).min(n),
    );
    Ok(StitchSign {
        clip: stitched.clip,
        span: Some(span),
        cap: false,
    })
}

/// Text → SMPL-X motion from the built-in (or any) lexicon. See the [module docs](self).
///
/// # Example
/// ```
/// use signbot::cerebral::Generator;
/// use signbot_cerebral::generate::{LexiconGenerator, PlanKind};
///
/// let mut generator = LexiconGenerator::builtin().unwrap();
/// let clip = generator.generate("Thank you, I want to buy milk.").unwrap();
/// assert_eq!(clip.fps, 30.0);
/// assert!(clip.duration() > 2.0 && clip.duration() < 8.0);
/// let plan = generator.plan("Hello Amit");
/// assert_eq!(plan[0].kind, PlanKind::Sign("HELLO".into()));
/// assert_eq!(plan[1].kind, PlanKind::Spelled(vec!["a".into(), "m".into(), "i".into(), "t".into()]));
/// ```
#[derive(Debug, Clone)]
pub struct LexiconGenerator {
    bank: Arc<SignBank>,
    options: StitchOptions,
}

impl LexiconGenerator {
    /// A generator over a sign bank with spoken-to-signed's stitching defaults.
    pub fn new(bank: Arc<SignBank>) -> Self {
        Self {
            bank,
            options: StitchOptions::default(),
        }
    }

    /// The built-in lexicon on the built-in skeleton.
    pub fn builtin() -> Result<Self, Error> {
        Ok(Self::new(Arc::new(SignBank::builtin()?)))
    }

    /// With other stitching options.
    pub fn with_stitch_options(mut self, options: StitchOptions) -> Self {
        self.options = options;
        self
    }

    /// The sign bank.
    pub fn bank(&self) -> &Arc<SignBank> {
        &self.bank
    }

    /// How a text would be signed.
    pub fn plan(&self, text: &str) -> Vec<Planned> {
        plan(self.bank.lexicon(), text)
    }

    /// Signs a text: the stitched clip with each sign's frames, and the plan.
    pub fn generate_stitched(&self, text: &str) -> Result<(Stitched, Vec<Planned>), Error> {
        let plan = self.plan(text);
        let mut parts = Vec::new();
        for p in &plan {
            match &p.kind {
                PlanKind::Sign(g) => parts.push(stitch_sign(&*self.bank.sign(g)?, true)),
                PlanKind::Spelled(units) => {
                    parts.push(spelled_word(&self.bank, units, &self.options)?)
                }
                PlanKind::Unmatched => {}
            }
        }
        if parts.is_empty() {
            return Err(Error::NothingToSign { text: text.into() });
        }
        let mut stitched = stitch(&parts, self.bank.synthesizer().skeleton(), &self.options)?;
        stitched.clip.text = Some(text.trim().to_owned());
        Ok((stitched, plan))
    }

    /// Fingerspells `word` letter by letter with the lexicon's manual alphabet, even when the
    /// lexicon has a sign for it (as a signer spells a name or a new word): the letters stitched
    /// as in a sentence, with the text set to the word. A word that cannot be spelled (no
    /// letters of the alphabet in it) is an error naming it.
    ///
    /// # Example
    /// ```
    /// use signbot_cerebral::generate::LexiconGenerator;
    ///
    /// let generator = LexiconGenerator::builtin().unwrap();
    /// let clip = generator.fingerspell("hello").unwrap();
    /// assert_eq!(clip.text.as_deref(), Some("hello"));
    /// assert!(clip.duration() > 1.0);
    /// assert!(generator.fingerspell("?!").is_err());
    /// ```
    pub fn fingerspell(&self, word: &str) -> Result<SmplxClip, Error> {
        let cleaned: String = word
            .trim()
            .to_lowercase()
            .chars()
            .filter(|c| c.is_alphanumeric())
            .collect();
        let units = match spell(self.bank.lexicon(), &cleaned) {
            Some(units) if !units.is_empty() => units,
            _ => return Err(Error::NothingToSign { text: word.into() }),
        };
        let part = spelled_word(&self.bank, &units, &self.options)?;
        let mut clip = part.clip;
        clip.text = Some(word.trim().to_owned());
        Ok(clip)
    }
}

impl Generator for LexiconGenerator {
    fn generate(&mut self, text: &str) -> Result<SmplxClip, CerebralError> {
        Ok(self.generate_stitched(text)?.0.clip)
    }
}
