//! BLEU-1…4 and ROUGE-L under the conventions of the sign-language translation literature.
//!
//! The same text scores very differently under the conventions papers use (up to ~80 points
//! apart), so every score here names its convention and carries a signature string; never compare
//! numbers across conventions.
//!
//! # Conventions
//!
//! | [`TextConvention`] | BLEU ([`BleuConvention`]) | ROUGE-L ([`RougeConvention`]) | used by |
//! |---|---|---|---|
//! | `sacrebleu` | `sacrebleu`: sacrebleu 2.6 corpus BLEU, 13a tokenizer, exp smoothing | `rouge-score`: Google rouge-score 0.1.2 F1 | generic MT, comparable across papers |
//! | `soke` | `signjoey`: sacrebleu 1.4.2 `raw_corpus_bleu` (no tokenizer, floor-0 smoothing) | `tf-seq2seq`: β = P/R | SOKE (`mGPT/metrics/utils.py`, `Rouge.py`) |
//! | `signjoey` | `signjoey` | `coco`: β = 1.2 | signjoey (Camgöz et al.), `mscoco_rouge.py` |
//! | `slrt` | `slrt`: sacrebleu 1.4.2 `corpus_bleu`, 13a, exp smoothing | `pltrdy`: PyPI `rouge` 1.0.1 | SLRT / Uni-Sign (SignBot's translator) |
//!
//! Other parts can be combined freely with [`bleu`] and [`rouge_l`]; [`BleuConvention::SacrebleuZh`]
//! (sacrebleu's `zh` tokenizer) and [`RougeConvention::F1Whitespace`] exist for that.
//!
//! # BLEU
//!
//! Corpus level, one reference per hypothesis. For n = 1…4: clipped n-gram matches
//! c_n = Σ_sentences Σ_g min(count_hyp(g), count_ref(g)), totals t_n = Σ max(len_hyp − n + 1, 0),
//! p_n = 100·c_n/t_n; BP = 1 if sys_len ≥ ref_len else exp(1 − ref_len/sys_len) (0 when
//! sys_len = 0); BLEU-n = BP·exp((1/n)·Σ_{m≤n} log p_m) with log 0 := −9 999 999 999 (so one zero
//! precision makes the score 0). Scores are on the 0–100 scale.
//!
//! * **sacrebleu 2.6** (`BLEU(max_ngram_order=n, tokenize='13a', smooth_method='exp')`): the k-th
//!   order with no match gets p = 100/(2^k·t_n); orders with t_n = 0 stop the loop (their p stays
//!   0); a corpus with no match at all scores 0.
//! * **sacrebleu 1.4.2** (vendored by signjoey, SOKE and SLRT): BLEU-1…4 are the cumulative
//!   `scores[n−1]` of one BLEU-4 computation; the same loop, but no early stop, so a corpus
//!   without a single match still gets smoothed precisions under exp smoothing (one wrong token:
//!   BLEU-1 = 50). `raw_corpus_bleu` uses no tokenizer and floor smoothing with value 0 (a zero
//!   count stays 0); `corpus_bleu` uses 13a and exp smoothing.
//!
//! Tokenizers (applied to the right-stripped line, then split on whitespace): `none` (whitespace
//! split), `13a` ([`tokenize_13a`], mteval-v13a as sacrebleu implements it), `zh`
//! ([`tokenize_zh`]). There is no lowercasing in any convention.
//!
//! # ROUGE-L
//!
//! LCS = longest common subsequence of token lists, P = LCS/|hyp|, R = LCS/|ref|, computed per
//! sentence pair and averaged over sentences (×100):
//!
//! * `rouge-score`: tokens = maximal runs of `[a-z0-9]` after Unicode lowercasing (everything
//!   else, Chinese included, is dropped); F = 2PR/(P + R); empty token lists score 0.
//! * `tf-seq2seq` (SOKE): tokens = the whitespace-normalised text split on `" "` (an empty text is
//!   one empty token, as in Python); β = P/(R + 1e−12), F = (1 + β²)·R·P/(R + β²·P + 1e−12).
//! * `coco` (signjoey): tokens = the raw text split on `" "`; F = (1 + 1.44)·P·R/(R + 1.44·P),
//!   0 if P or R is 0; the average is accumulated as Σ F_i/n.
//! * `pltrdy` (PyPI `rouge` 1.0.1, `get_scores(avg=True)`): each text is split into sentences on
//!   `"."` (empty pieces dropped, whitespace normalised), words on `" "`; m, n = numbers of
//!   **distinct** words of reference / hypothesis; L = size of the union over (reference sentence,
//!   hypothesis sentence) of the set of words on the LCS (reconstructed as the package does);
//!   P = L/n, R = L/m, F = 2PR/(P + R + 1e−8). The package raises an error on a text with no
//!   sentence (e.g. an empty hypothesis); here such a pair scores 0.
//! * `f1-whitespace`: whitespace tokens, F = 2PR/(P + R), 0 without a match.
//!
//! # Character level
//!
//! [`TextLevel::Char`] first rewrites every text as its non-whitespace characters joined by single
//! spaces (the CSL-Daily convention of Uni-Sign, and what SOKE's `level='char'` BLEU sees). It is
//! applied before any convention's tokenizer. (SOKE's own character-level ROUGE splits the raw
//! string into characters, spaces included; on text without spaces the two agree.)

use std::collections::HashMap;
use std::fmt;
use std::str::FromStr;

use super::MetricsError;

/// The log of zero used by sacrebleu (`my_log`).
const LOG_ZERO: f64 = -9_999_999_999.0;

/// Highest n-gram order of BLEU here.
pub const MAX_ORDER: usize = 4;

// ---------------------------------------------------------------------------------------------
// Conventions

/// A named text-metric convention: which BLEU and which ROUGE-L, as one paper family computes
/// them. The names ([`Self::name`]) are stable; the CLI takes them with `--convention`.
///
/// # Example
/// ```
/// use signbot_metrics::text::TextConvention;
/// let c: TextConvention = "soke".parse().unwrap();
/// assert_eq!(c, TextConvention::Soke);
/// assert_eq!(c.bleu().name(), "signjoey");
/// assert_eq!(c.rouge().name(), "tf-seq2seq");
/// assert!("bleurt".parse::<TextConvention>().is_err());
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum TextConvention {
    /// `sacrebleu`: sacrebleu 2.6 BLEU (13a, exp) and rouge-score 0.1.2 ROUGE-L F1.
    Sacrebleu,
    /// `soke`: signjoey BLEU (sacrebleu 1.4.2 `raw_corpus_bleu`) and tf_seq2seq ROUGE-L (β = P/R).
    Soke,
    /// `signjoey`: signjoey BLEU and coco-caption ROUGE-L (β = 1.2).
    Signjoey,
    /// `slrt`: SLRT / Uni-Sign BLEU (sacrebleu 1.4.2 `corpus_bleu`, 13a, exp) and PyPI `rouge`
    /// 1.0.1 ROUGE-L.
    Slrt,
}

impl TextConvention {
    /// Every convention, in the order the CLI lists them.
    pub const ALL: [TextConvention; 4] = [Self::Sacrebleu, Self::Soke, Self::Signjoey, Self::Slrt];

    /// The stable name (CLI, JSON).
    pub fn name(self) -> &'static str {
        match self {
            Self::Sacrebleu => "sacrebleu",
            Self::Soke => "soke",
            Self::Signjoey => "signjoey",
            Self::Slrt => "slrt",
        }
    }

    /// Its BLEU convention.
    pub fn bleu(self) -> BleuConvention {
        match self {
            Self::Sacrebleu => BleuConvention::Sacrebleu,
            Self::Soke | Self::Signjoey => BleuConvention::Signjoey,
            Self::Slrt => BleuConvention::Slrt,
        }
    }

    /// Its ROUGE-L convention.
    pub fn rouge(self) -> RougeConvention {
        match self {
            Self::Sacrebleu => RougeConvention::RougeScore,
            Self::Soke => RougeConvention::TfSeq2seq,
            Self::Signjoey => RougeConvention::Coco,
            Self::Slrt => RougeConvention::Pltrdy,
        }
    }

    /// Who uses it, in a few words.
    pub fn description(self) -> &'static str {
        match self {
            Self::Sacrebleu => {
                "sacrebleu 2.6 corpus BLEU (13a, exp smoothing) + rouge-score 0.1.2 ROUGE-L F1"
            }
            Self::Soke => {
                "SOKE: sacrebleu 1.4.2 raw_corpus_bleu (no tokenizer, floor 0) + tf_seq2seq ROUGE-L (beta = P/R)"
            }
            Self::Signjoey => {
                "signjoey: sacrebleu 1.4.2 raw_corpus_bleu (no tokenizer, floor 0) + coco ROUGE-L (beta = 1.2)"
            }
            Self::Slrt => {
                "SLRT / Uni-Sign: sacrebleu 1.4.2 corpus_bleu (13a, exp smoothing) + PyPI rouge 1.0.1 ROUGE-L"
            }
        }
    }
}

/// A BLEU convention (stable names: `sacrebleu`, `sacrebleu-zh`, `signjoey`, `slrt`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum BleuConvention {
    /// sacrebleu 2.6 `BLEU(max_ngram_order=n, tokenize='13a', smooth_method='exp')`.
    Sacrebleu,
    /// The same with `tokenize='zh'` (Chinese characters split, then 13a-style punctuation).
    SacrebleuZh,
    /// sacrebleu 1.4.2 `raw_corpus_bleu(...).scores` (signjoey, SOKE): no tokenizer, floor 0.
    Signjoey,
    /// sacrebleu 1.4.2 `corpus_bleu(..., tokenize='13a').scores` (SLRT, Uni-Sign): exp smoothing.
    Slrt,
}

impl BleuConvention {
    /// Every BLEU convention.
    pub const ALL: [BleuConvention; 4] = [
        Self::Sacrebleu,
        Self::SacrebleuZh,
        Self::Signjoey,
        Self::Slrt,
    ];

    /// The stable name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Sacrebleu => "sacrebleu",
            Self::SacrebleuZh => "sacrebleu-zh",
            Self::Signjoey => "signjoey",
            Self::Slrt => "slrt",
        }
    }

    /// The tokenizer it applies.
    pub fn tokenizer(self) -> BleuTokenizer {
        match self {
            Self::Sacrebleu | Self::Slrt => BleuTokenizer::Thirteen,
            Self::SacrebleuZh => BleuTokenizer::Zh,
            Self::Signjoey => BleuTokenizer::None,
        }
    }

    /// The signature string the reference tool would print for it (sacrebleu 2.6 BLEU-4 form, or
    /// sacrebleu 1.4.2 form).
    pub fn signature(self) -> &'static str {
        match self {
            Self::Sacrebleu => "nrefs:1|case:mixed|eff:no|tok:13a|smooth:exp|version:2.6.0",
            Self::SacrebleuZh => "nrefs:1|case:mixed|eff:no|tok:zh|smooth:exp|version:2.6.0",
            Self::Signjoey => "BLEU+case.mixed+numrefs.1+smooth.floor+tok.none+version.1.4.2",
            Self::Slrt => "BLEU+case.mixed+numrefs.1+smooth.exp+tok.13a+version.1.4.2",
        }
    }
}

/// A ROUGE-L convention (stable names: `rouge-score`, `tf-seq2seq`, `coco`, `pltrdy`,
/// `f1-whitespace`). See the [module docs](self) for each definition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum RougeConvention {
    /// Google rouge-score 0.1.2, `RougeScorer(['rougeL'], use_stemmer=False)`, F1.
    RougeScore,
    /// tf_seq2seq `rouge_l_sentence_level` (SOKE): β = P/R.
    TfSeq2seq,
    /// coco-caption `calc_score` (signjoey): β = 1.2.
    Coco,
    /// PyPI `rouge` 1.0.1 (pltrdy) summary-level ROUGE-L (SLRT, Uni-Sign).
    Pltrdy,
    /// Sentence-level LCS F1 on whitespace tokens.
    F1Whitespace,
}

impl RougeConvention {
    /// Every ROUGE-L convention.
    pub const ALL: [RougeConvention; 5] = [
        Self::RougeScore,
        Self::TfSeq2seq,
        Self::Coco,
        Self::Pltrdy,
        Self::F1Whitespace,
    ];

    /// The stable name.
    pub fn name(self) -> &'static str {
        match self {
            Self::RougeScore => "rouge-score",
            Self::TfSeq2seq => "tf-seq2seq",
            Self::Coco => "coco",
            Self::Pltrdy => "pltrdy",
            Self::F1Whitespace => "f1-whitespace",
        }
    }

    /// A signature string: implementation, F definition, tokens, averaging.
    pub fn signature(self) -> &'static str {
        match self {
            Self::RougeScore => {
                "rougeL|impl:rouge-score-0.1.2|f:f1|tok:lower-alnum|stem:no|avg:sentence|scale:100"
            }
            Self::TfSeq2seq => {
                "rougeL|impl:tf_seq2seq|f:beta=P/R|tok:whitespace|avg:sentence|scale:100"
            }
            Self::Coco => "rougeL|impl:coco-caption|f:beta=1.2|tok:space|avg:sentence|scale:100",
            Self::Pltrdy => {
                "rougeL|impl:rouge-1.0.1|f:f1+1e-8|tok:space,sentences:.|words:distinct|avg:sentence|scale:100"
            }
            Self::F1Whitespace => "rougeL|impl:lcs|f:f1|tok:whitespace|avg:sentence|scale:100",
        }
    }
}

/// Word or character level (see the [module docs](self#character-level)).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
#[non_exhaustive]
pub enum TextLevel {
    /// Texts as given.
    #[default]
    Word,
    /// Non-whitespace characters joined by single spaces.
    Char,
}

impl TextLevel {
    /// The stable name (`word`, `char`).
    pub fn name(self) -> &'static str {
        match self {
            Self::Word => "word",
            Self::Char => "char",
        }
    }

    /// Applies the level to one text.
    ///
    /// # Example
    /// ```
    /// use signbot_metrics::text::TextLevel;
    /// assert_eq!(TextLevel::Char.apply("我很 喜欢"), "我 很 喜 欢");
    /// assert_eq!(TextLevel::Word.apply("a  b"), "a  b");
    /// ```
    pub fn apply(self, text: &str) -> String {
        match self {
            Self::Word => text.to_owned(),
            Self::Char => {
                let mut out = String::with_capacity(text.len() * 2);
                for c in text.chars().filter(|&c| !is_py_space(c)) {
                    if !out.is_empty() {
                        out.push(' ');
                    }
                    out.push(c);
                }
                out
            }
        }
    }
}

macro_rules! named_enum {
    ($ty:ty, $kind:literal) => {
        impl FromStr for $ty {
            type Err = MetricsError;
            fn from_str(s: &str) -> Result<Self, Self::Err> {
                <$ty>::ALL
                    .iter()
                    .copied()
                    .find(|c| c.name() == s)
                    .ok_or_else(|| MetricsError::UnknownName {
                        kind: $kind,
                        name: s.to_owned(),
                        known: <$ty>::ALL
                            .iter()
                            .map(|c| c.name())
                            .collect::<Vec<_>>()
                            .join(", "),
                    })
            }
        }
        impl fmt::Display for $ty {
            fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
                f.write_str(self.name())
            }
        }
    };
}

named_enum!(TextConvention, "text convention");
named_enum!(BleuConvention, "BLEU convention");
named_enum!(RougeConvention, "ROUGE-L convention");

impl FromStr for TextLevel {
    type Err = MetricsError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "word" => Ok(Self::Word),
            "char" => Ok(Self::Char),
            _ => Err(MetricsError::UnknownName {
                kind: "text level",
                name: s.to_owned(),
                known: "word, char".into(),
            }),
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Python string semantics

/// Python's `str.isspace` (Unicode White_Space plus the information separators U+001C–U+001F).
fn is_py_space(c: char) -> bool {
    c.is_whitespace() || ('\u{1c}'..='\u{1f}').contains(&c)
}

/// Python's `str.split()` (runs of whitespace, no empty pieces).
fn py_split(s: &str) -> Vec<&str> {
    s.split(is_py_space).filter(|w| !w.is_empty()).collect()
}

/// Python's `str.rstrip()`.
fn py_rstrip(s: &str) -> &str {
    s.trim_end_matches(is_py_space)
}

/// Python's `str.strip()`.
fn py_strip(s: &str) -> &str {
    s.trim_matches(is_py_space)
}

// ---------------------------------------------------------------------------------------------
// Tokenizers

/// A BLEU tokenizer.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum BleuTokenizer {
    /// No tokenization: the text is split on whitespace (sacrebleu `none`).
    None,
    /// mteval-v13a ([`tokenize_13a`]).
    Thirteen,
    /// sacrebleu's `zh` ([`tokenize_zh`]).
    Zh,
}

impl BleuTokenizer {
    /// The tokenized line (tokens separated by single spaces for `13a`/`zh`; unchanged for `none`).
    pub fn apply(self, line: &str) -> String {
        match self {
            Self::None => line.to_owned(),
            Self::Thirteen => tokenize_13a(line),
            Self::Zh => tokenize_zh(line),
        }
    }
}

/// The punctuation class of 13a's first rule: `[\{-\~\[-\` -\&\(-\+\:-\@\/]`.
fn is_13a_punct(c: char) -> bool {
    matches!(c, '{'..='~' | '['..='`' | ' '..='&' | '('..='+' | ':'..='@' | '/')
}

/// `re.sub(r'(A)(B)', repl, s)` for single-character classes A and B: left to right, a match
/// consumes both characters.
fn sub_pairs(
    s: &[char],
    first: impl Fn(char) -> bool,
    second: impl Fn(char) -> bool,
    emit: impl Fn(char, char, &mut Vec<char>),
) -> Vec<char> {
    let mut out = Vec::with_capacity(s.len() + s.len() / 2);
    let mut i = 0;
    while i < s.len() {
        if i + 1 < s.len() && first(s[i]) && second(s[i + 1]) {
            emit(s[i], s[i + 1], &mut out);
            i += 2;
        } else {
            out.push(s[i]);
            i += 1;
        }
    }
    out
}

/// The regular expressions shared by the 13a and zh tokenizers (sacrebleu's `TokenizerRegexp`),
/// then whitespace normalisation.
fn post_tokenize(line: &str) -> String {
    let is_digit = |c: char| c.is_ascii_digit();
    let is_dot_comma = |c: char| c == '.' || c == ',';
    let mut s: Vec<char> = Vec::with_capacity(line.len() * 2);
    for c in line.chars() {
        if is_13a_punct(c) {
            s.extend([' ', c, ' ']);
        } else {
            s.push(c);
        }
    }
    // Period and comma unless preceded by a digit: ([^0-9])([\.,]) → "\1 \2 ".
    let s = sub_pairs(
        &s,
        |c| !is_digit(c),
        is_dot_comma,
        |a, b, o| o.extend([a, ' ', b, ' ']),
    );
    // Period and comma unless followed by a digit: ([\.,])([^0-9]) → " \1 \2".
    let s = sub_pairs(
        &s,
        is_dot_comma,
        |c| !is_digit(c),
        |a, b, o| o.extend([' ', a, ' ', b]),
    );
    // Dash preceded by a digit: ([0-9])(-) → "\1 \2 ".
    let s = sub_pairs(
        &s,
        is_digit,
        |c| c == '-',
        |a, b, o| o.extend([a, ' ', b, ' ']),
    );
    let s: String = s.into_iter().collect();
    py_split(&s).join(" ")
}

/// sacrebleu's 13a tokenizer (mteval-v13a): drops `<skipped>`, joins `-\n`, unescapes
/// `&quot; &amp; &lt; &gt;`, separates ASCII punctuation except `'` `-` `.` `,`, separates `.`
/// and `,` unless between digits, separates a dash after a digit, normalises whitespace.
///
/// # Example
/// ```
/// use signbot_metrics::text::tokenize_13a;
/// assert_eq!(tokenize_13a("Hello, world! It's fine."), "Hello , world ! It's fine .");
/// assert_eq!(tokenize_13a("3.14 and 1,000 in 2019-2020"), "3.14 and 1,000 in 2019 - 2020");
/// ```
pub fn tokenize_13a(line: &str) -> String {
    let mut s = line
        .replace("<skipped>", "")
        .replace("-\n", "")
        .replace('\n', " ");
    if s.contains('&') {
        s = s
            .replace("&quot;", "\"")
            .replace("&amp;", "&")
            .replace("&lt;", "<")
            .replace("&gt;", ">");
    }
    post_tokenize(&format!(" {s} "))
}

/// Whether sacrebleu's `zh` tokenizer treats `c` as a Chinese character. The table is sacrebleu's,
/// including its quirk: the two supplementary-plane ranges are written as `'\u20000'` and
/// `'\u2f800'` (a BMP character followed by a digit), so Python's string comparison makes them
/// U+2001–U+2A6D and U+2F81–U+2FA1 (which covers most of General Punctuation).
fn is_zh_char(c: char) -> bool {
    const RANGES: [(u32, u32); 22] = [
        (0x3400, 0x4db5),
        (0x4e00, 0x9fa5),
        (0x9fa6, 0x9fbb),
        (0xf900, 0xfa2d),
        (0xfa30, 0xfa6a),
        (0xfa70, 0xfad9),
        (0x2001, 0x2a6d), // '\u20000' <= c <= '\u2a6d6'
        (0x2f81, 0x2fa1), // '\u2f800' <= c <= '\u2fa1d'
        (0xff00, 0xffef),
        (0x2e80, 0x2eff),
        (0x3000, 0x303f),
        (0x31c0, 0x31ef),
        (0x2f00, 0x2fdf),
        (0x2ff0, 0x2fff),
        (0x3100, 0x312f),
        (0x31a0, 0x31bf),
        (0xfe10, 0xfe1f),
        (0xfe30, 0xfe4f),
        (0x2600, 0x26ff),
        (0x2700, 0x27bf),
        (0x3200, 0x32ff),
        (0x3300, 0x33ff),
    ];
    let u = c as u32;
    RANGES.iter().any(|&(a, b)| a <= u && u <= b)
}

/// sacrebleu 2.6's `zh` tokenizer: strips the line, puts spaces around every Chinese character
/// (see the table's quirk in the source), then applies 13a's punctuation rules.
///
/// # Example
/// ```
/// use signbot_metrics::text::tokenize_zh;
/// assert_eq!(tokenize_zh("我喜欢吃苹果。"), "我 喜 欢 吃 苹 果 。");
/// ```
pub fn tokenize_zh(line: &str) -> String {
    let mut s = String::with_capacity(line.len() * 3);
    for c in py_strip(line).chars() {
        if is_zh_char(c) {
            s.push(' ');
            s.push(c);
            s.push(' ');
        } else {
            s.push(c);
        }
    }
    post_tokenize(&s)
}

// ---------------------------------------------------------------------------------------------
// BLEU

/// Smoothing of zero n-gram counts.
#[derive(Debug, Clone, Copy, PartialEq)]
#[non_exhaustive]
pub enum Smoothing {
    /// None: a zero count gives precision 0.
    None,
    /// `floor`: a zero count gives precision 100·v/t_n.
    Floor(f64),
    /// `exp` (mteval): the k-th order with a zero count gives 100/(2^k·t_n).
    Exp,
}

/// BLEU's sufficient statistics over a corpus (orders 1…4).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct BleuStats {
    /// Clipped n-gram matches per order.
    pub correct: [u64; MAX_ORDER],
    /// Hypothesis n-grams per order.
    pub total: [u64; MAX_ORDER],
    /// Hypothesis tokens.
    pub sys_len: u64,
    /// Reference tokens.
    pub ref_len: u64,
}

impl BleuStats {
    /// The statistics of a corpus (one reference per hypothesis), after `tokenizer` on each
    /// right-stripped line.
    ///
    /// # Example
    /// ```
    /// use signbot_metrics::text::{BleuStats, BleuTokenizer};
    /// let s = BleuStats::from_corpus(&["the cat is on the mat"], &["the cat sat on the mat"],
    ///     BleuTokenizer::Thirteen).unwrap();
    /// assert_eq!(s.correct, [5, 3, 1, 0]);
    /// assert_eq!(s.total, [6, 5, 4, 3]);
    /// ```
    pub fn from_corpus<H: AsRef<str>, R: AsRef<str>>(
        hypotheses: &[H],
        references: &[R],
        tokenizer: BleuTokenizer,
    ) -> Result<Self, MetricsError> {
        check_corpus(hypotheses.len(), references.len())?;
        let mut stats = Self::default();
        for (h, r) in hypotheses.iter().zip(references) {
            let h = tokenizer.apply(py_rstrip(h.as_ref()));
            let r = tokenizer.apply(py_rstrip(r.as_ref()));
            let (h, r) = (py_split(&h), py_split(&r));
            stats.sys_len += h.len() as u64;
            stats.ref_len += r.len() as u64;
            for n in 1..=MAX_ORDER {
                let hyp_counts = ngram_counts(&h, n);
                let ref_counts = ngram_counts(&r, n);
                for (gram, &count) in &hyp_counts {
                    let matched = ref_counts.get(*gram).copied().unwrap_or(0);
                    stats.correct[n - 1] += count.min(matched);
                    stats.total[n - 1] += count;
                }
            }
        }
        Ok(stats)
    }

    /// The brevity penalty.
    pub fn brevity_penalty(&self) -> f64 {
        if self.sys_len < self.ref_len {
            if self.sys_len > 0 {
                (1.0 - self.ref_len as f64 / self.sys_len as f64).exp()
            } else {
                0.0
            }
        } else {
            1.0
        }
    }
}

fn ngram_counts<'t, 'a>(tokens: &'t [&'a str], n: usize) -> HashMap<&'t [&'a str], u64> {
    let mut counts = HashMap::new();
    for w in tokens.windows(n) {
        *counts.entry(w).or_insert(0) += 1;
    }
    counts
}

/// One BLEU value with its precisions (sacrebleu 2.6 `compute_bleu`).
#[derive(Debug, Clone, PartialEq)]
pub struct Bleu26 {
    /// The score (0–100).
    pub score: f64,
    /// The (smoothed) precisions of orders 1…max order.
    pub precisions: Vec<f64>,
    /// The brevity penalty.
    pub bp: f64,
}

/// sacrebleu 2.6's `BLEU.compute_bleu` on the first `max_order` orders of `stats`.
///
/// # Example
/// ```
/// use signbot_metrics::text::{sacrebleu_bleu, BleuStats, BleuTokenizer, Smoothing};
/// let s = BleuStats::from_corpus(&["a dog runs"], &["the dog runs in the park"],
///     BleuTokenizer::None).unwrap();
/// let b = sacrebleu_bleu(&s, 2, Smoothing::Floor(0.0), true);
/// assert!((b.score - 21.23952943896613).abs() < 1e-12);
/// ```
///
/// # Panics
/// If `max_order` is not in 1…4.
pub fn sacrebleu_bleu(
    stats: &BleuStats,
    max_order: usize,
    smoothing: Smoothing,
    effective_order: bool,
) -> Bleu26 {
    assert!(
        (1..=MAX_ORDER).contains(&max_order),
        "max_order must be 1..=4"
    );
    let bp = stats.brevity_penalty();
    let mut precisions = vec![0.0; max_order];
    if stats.correct[..max_order].iter().all(|&c| c == 0) {
        return Bleu26 {
            score: 0.0,
            precisions,
            bp,
        };
    }
    let mut smooth_mteval = 1.0;
    let mut eff_order = max_order;
    for n in 1..=max_order {
        let (c, t) = (stats.correct[n - 1], stats.total[n - 1]);
        if t == 0 {
            break;
        }
        if effective_order {
            eff_order = n;
        }
        precisions[n - 1] = smoothed_precision(c, t, smoothing, &mut smooth_mteval);
    }
    let sum = precisions[..eff_order]
        .iter()
        .fold(0.0, |acc, &p| acc + my_log(p));
    Bleu26 {
        score: bp * (sum / eff_order as f64).exp(),
        precisions,
        bp,
    }
}

/// BLEU-1…4 as sacrebleu 1.4.2 (vendored by signjoey, SOKE and SLRT) computes them.
#[derive(Debug, Clone, PartialEq)]
pub struct Bleu142 {
    /// Cumulative scores BLEU-1…4 (`.scores`).
    pub scores: [f64; MAX_ORDER],
    /// The (smoothed) precisions.
    pub precisions: [f64; MAX_ORDER],
    /// The brevity penalty.
    pub bp: f64,
}

/// sacrebleu 1.4.2's `compute_bleu` as vendored by signjoey/SOKE/SLRT (returning the cumulative
/// `scores` list). Its `use_effective_order` flag does not change those scores, so it is not a
/// parameter.
///
/// # Example
/// ```
/// use signbot_metrics::text::{sacrebleu_142_bleu, BleuStats, BleuTokenizer, Smoothing};
/// // One wrong token: 1.4.2 still smooths BLEU-1 to 50 (2.6 returns 0).
/// let s = BleuStats::from_corpus(&["x"], &["y"], BleuTokenizer::Thirteen).unwrap();
/// // exp(ln 50) as Python computes it: 49.99999999999999.
/// assert!((sacrebleu_142_bleu(&s, Smoothing::Exp).scores[0] - 50.0).abs() < 1e-12);
/// ```
pub fn sacrebleu_142_bleu(stats: &BleuStats, smoothing: Smoothing) -> Bleu142 {
    let mut precisions = [0.0; MAX_ORDER];
    let mut smooth_mteval = 1.0;
    for ((p, &c), &t) in precisions.iter_mut().zip(&stats.correct).zip(&stats.total) {
        if t == 0 {
            break;
        }
        *p = smoothed_precision(c, t, smoothing, &mut smooth_mteval);
    }
    let bp = stats.brevity_penalty();
    let scores = std::array::from_fn(|k| {
        let order = k + 1;
        let sum = precisions[..order]
            .iter()
            .fold(0.0, |acc, &p| acc + my_log(p));
        bp * (sum / order as f64).exp()
    });
    Bleu142 {
        scores,
        precisions,
        bp,
    }
}

fn smoothed_precision(c: u64, t: u64, smoothing: Smoothing, smooth_mteval: &mut f64) -> f64 {
    if c == 0 {
        match smoothing {
            Smoothing::Exp => {
                *smooth_mteval *= 2.0;
                100.0 / (*smooth_mteval * t as f64)
            }
            Smoothing::Floor(v) => 100.0 * v / t as f64,
            Smoothing::None => 0.0,
        }
    } else {
        100.0 * c as f64 / t as f64
    }
}

fn my_log(p: f64) -> f64 {
    if p == 0.0 {
        LOG_ZERO
    } else {
        p.ln()
    }
}

/// BLEU-1…4 of a corpus under one convention.
#[derive(Debug, Clone, PartialEq)]
pub struct BleuScore {
    /// The convention.
    pub convention: BleuConvention,
    /// BLEU-1…4 (0–100).
    pub bleu: [f64; MAX_ORDER],
    /// The precisions of the BLEU-4 computation (smoothed where the convention smooths).
    pub precisions: [f64; MAX_ORDER],
    /// The brevity penalty.
    pub bp: f64,
    /// The sufficient statistics (`counts` = `stats.correct`, `totals` = `stats.total`).
    pub stats: BleuStats,
}

impl BleuScore {
    /// The convention's signature string.
    pub fn signature(&self) -> &'static str {
        self.convention.signature()
    }
}

/// BLEU-1…4 of a corpus (parallel hypotheses and references, one reference each).
///
/// # Example
/// ```
/// use signbot_metrics::text::{bleu, BleuConvention};
/// let b = bleu(&["the cat is on the mat"], &["the cat sat on the mat"], BleuConvention::Sacrebleu)
///     .unwrap();
/// assert!((b.bleu[3] - 37.99178428257963).abs() < 1e-9);
/// // signjoey / SOKE: no smoothing, so the missing 4-gram match gives BLEU-4 = 0.
/// let s = bleu(&["the cat is on the mat"], &["the cat sat on the mat"], BleuConvention::Signjoey)
///     .unwrap();
/// assert_eq!(s.bleu[3], 0.0);
/// ```
pub fn bleu<H: AsRef<str>, R: AsRef<str>>(
    hypotheses: &[H],
    references: &[R],
    convention: BleuConvention,
) -> Result<BleuScore, MetricsError> {
    let stats = BleuStats::from_corpus(hypotheses, references, convention.tokenizer())?;
    let (bleu, precisions, bp) = match convention {
        BleuConvention::Sacrebleu | BleuConvention::SacrebleuZh => {
            let scores: [f64; MAX_ORDER] =
                std::array::from_fn(|k| sacrebleu_bleu(&stats, k + 1, Smoothing::Exp, false).score);
            let b4 = sacrebleu_bleu(&stats, MAX_ORDER, Smoothing::Exp, false);
            let mut precisions = [0.0; MAX_ORDER];
            precisions.copy_from_slice(&b4.precisions);
            (scores, precisions, b4.bp)
        }
        BleuConvention::Signjoey => {
            let b = sacrebleu_142_bleu(&stats, Smoothing::Floor(0.0));
            (b.scores, b.precisions, b.bp)
        }
        BleuConvention::Slrt => {
            let b = sacrebleu_142_bleu(&stats, Smoothing::Exp);
            (b.scores, b.precisions, b.bp)
        }
    };
    Ok(BleuScore {
        convention,
        bleu,
        precisions,
        bp,
        stats,
    })
}

fn check_corpus(hypotheses: usize, references: usize) -> Result<(), MetricsError> {
    if hypotheses != references {
        return Err(MetricsError::LengthMismatch {
            hypotheses,
            references,
        });
    }
    if hypotheses == 0 {
        return Err(MetricsError::EmptyCorpus);
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------------
// ROUGE-L

/// ROUGE-L of a corpus under one convention: the means over sentence pairs, 0–100.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RougeScore {
    /// The convention.
    pub convention: RougeConvention,
    /// F-measure (the reported ROUGE-L).
    pub f: f64,
    /// Precision.
    pub p: f64,
    /// Recall.
    pub r: f64,
}

impl RougeScore {
    /// The convention's signature string.
    pub fn signature(&self) -> &'static str {
        self.convention.signature()
    }
}

/// Bound on the word pairs of one sentence pair's longest common subsequence (n × m): 10^9,
/// about 31,600 words each. The LCS is linear in memory but quadratic in time (10^9 pairs: a few
/// seconds optimized); past it ROUGE-L refuses with [`MetricsError::SentenceTooLong`].
pub const MAX_LCS_CELLS: usize = 1_000_000_000;

fn check_lcs(n: usize, m: usize) -> Result<(), MetricsError> {
    if n.checked_mul(m).is_none_or(|cells| cells > MAX_LCS_CELLS) {
        return Err(MetricsError::SentenceTooLong {
            hyp_words: n,
            ref_words: m,
        });
    }
    Ok(())
}

/// Length of the longest common subsequence.
fn lcs_len<T: PartialEq>(a: &[T], b: &[T]) -> usize {
    let mut prev = vec![0usize; b.len() + 1];
    let mut cur = vec![0usize; b.len() + 1];
    for x in a {
        for (j, y) in b.iter().enumerate() {
            cur[j + 1] = if x == y {
                prev[j] + 1
            } else {
                prev[j + 1].max(cur[j])
            };
        }
        std::mem::swap(&mut prev, &mut cur);
    }
    prev[b.len()]
}

/// Row `i` of the PyPI `rouge` package's LCS table (`table[i][0..=cols]`) from row `i - 1`.
fn lcs_row<T: PartialEq>(prev: &[u32], row: &mut [u32], x: &T, y: &[T]) {
    row[0] = 0;
    for j in 1..row.len() {
        row[j] = if *x == y[j - 1] {
            prev[j - 1] + 1
        } else {
            prev[j].max(row[j - 1])
        };
    }
}

/// The LCS as `rouge` 1.0.1's `_recon_lcs(x, y)` reconstructs it (its tie-breaking: go up only
/// when strictly better, else left).
///
/// The package keeps the whole (n+1)×(m+1) table (a 20,000-word sentence pair: 3 GB); this walks
/// the same path keeping every k-th row (k ≈ √n) and recomputing one block of k rows at a time
/// from the checkpoint above it, only as far right as the path still is: memory
/// O((n/k + k)·m) = O(√n·m) (20,000 words: 20 MB), time at most twice the table's.
fn recon_lcs<'a>(x: &[&'a str], y: &[&'a str]) -> Vec<&'a str> {
    let (n, m) = (x.len(), y.len());
    if n == 0 || m == 0 {
        return Vec::new();
    }
    let k = (n as f64).sqrt().ceil().max(1.0) as usize;
    let w = m + 1;
    // Checkpoint c is row c·k.
    let mut checkpoints: Vec<u32> = vec![0; w];
    let mut prev = vec![0u32; w];
    let mut row = vec![0u32; w];
    for i in 1..=n {
        lcs_row(&prev, &mut row, &x[i - 1], y);
        std::mem::swap(&mut prev, &mut row);
        if i % k == 0 && i < n {
            checkpoints.extend_from_slice(&prev);
        }
    }
    let (mut i, mut j) = (n, m);
    let mut out = Vec::new();
    // Rows start..=end of the current block, columns 0..=cols.
    let mut block: Vec<u32> = Vec::with_capacity((k + 1) * w);
    while i > 0 && j > 0 {
        let start = (i - 1) / k * k;
        let cols = j + 1;
        block.clear();
        block.extend_from_slice(&checkpoints[start / k * w..start / k * w + cols]);
        for r in start + 1..=i {
            let base = (r - 1 - start) * cols;
            block.resize(base + 2 * cols, 0);
            let (above, current) = block[base..].split_at_mut(cols);
            lcs_row(above, current, &x[r - 1], &y[..j]);
        }
        let t = |r: usize, c: usize| block[(r - start) * cols + c];
        while i > start && j > 0 {
            if x[i - 1] == y[j - 1] {
                out.push(x[i - 1]);
                i -= 1;
                j -= 1;
            } else if t(i - 1, j) > t(i, j - 1) {
                i -= 1;
            } else {
                j -= 1;
            }
        }
    }
    out.reverse();
    out
}

/// rouge-score's tokenizer: lowercase, every non-`[a-z0-9]` character is a separator.
fn rouge_score_tokens(text: &str) -> Vec<String> {
    text.to_lowercase()
        .split(|c: char| !(c.is_ascii_lowercase() || c.is_ascii_digit()))
        .filter(|w| !w.is_empty())
        .map(str::to_owned)
        .collect()
}

/// `" ".join(s.split()).split(" ")`: whitespace tokens, or one empty token for a blank text.
fn normalised_space_tokens(s: &str) -> Vec<&str> {
    let words = py_split(s);
    if words.is_empty() {
        vec![""]
    } else {
        words
    }
}

/// (f, p, r) of one sentence pair, on the 0–1 scale.
fn rouge_pair(
    hyp: &str,
    reference: &str,
    convention: RougeConvention,
) -> Result<(f64, f64, f64), MetricsError> {
    match convention {
        RougeConvention::RougeScore => {
            let (t, p) = (rouge_score_tokens(reference), rouge_score_tokens(hyp));
            if t.is_empty() || p.is_empty() {
                return Ok((0.0, 0.0, 0.0));
            }
            check_lcs(t.len(), p.len())?;
            let lcs = lcs_len(&t, &p) as f64;
            let precision = lcs / p.len() as f64;
            let recall = lcs / t.len() as f64;
            let f = if precision + recall > 0.0 {
                2.0 * precision * recall / (precision + recall)
            } else {
                0.0
            };
            Ok((f, precision, recall))
        }
        RougeConvention::TfSeq2seq => {
            let (e, r) = (
                normalised_space_tokens(hyp),
                normalised_space_tokens(reference),
            );
            check_lcs(e.len(), r.len())?;
            let lcs = lcs_len(&e, &r) as f64;
            let r_lcs = lcs / r.len() as f64;
            let p_lcs = lcs / e.len() as f64;
            let beta = p_lcs / (r_lcs + 1e-12);
            let b2 = beta * beta;
            let num = (1.0 + b2) * r_lcs * p_lcs;
            let denom = r_lcs + b2 * p_lcs;
            Ok((num / (denom + 1e-12), p_lcs, r_lcs))
        }
        RougeConvention::Coco => {
            let c: Vec<&str> = hyp.split(' ').collect();
            let r: Vec<&str> = reference.split(' ').collect();
            check_lcs(r.len(), c.len())?;
            let lcs = lcs_len(&r, &c) as f64;
            let prec = lcs / c.len() as f64;
            let rec = lcs / r.len() as f64;
            let b2 = 1.2 * 1.2;
            let f = if prec != 0.0 && rec != 0.0 {
                ((1.0 + b2) * prec * rec) / (rec + b2 * prec)
            } else {
                0.0
            };
            Ok((f, prec, rec))
        }
        RougeConvention::Pltrdy => pltrdy_pair(hyp, reference),
        RougeConvention::F1Whitespace => {
            let (h, r) = (py_split(hyp), py_split(reference));
            check_lcs(h.len(), r.len())?;
            let lcs = lcs_len(&h, &r);
            if lcs == 0 {
                return Ok((0.0, 0.0, 0.0));
            }
            let p = lcs as f64 / h.len() as f64;
            let r = lcs as f64 / r.len() as f64;
            Ok((2.0 * p * r / (p + r), p, r))
        }
    }
}

/// `[" ".join(_.split()) for _ in text.split(".") if len(_) > 0]`.
fn pltrdy_sentences(text: &str) -> Vec<String> {
    text.split('.')
        .filter(|s| !s.is_empty())
        .map(|s| py_split(s).join(" "))
        .collect()
}

/// PyPI `rouge` 1.0.1 `rouge_l_summary_level` (exclusive = true) of one text pair.
fn pltrdy_pair(hyp: &str, reference: &str) -> Result<(f64, f64, f64), MetricsError> {
    let hyp_sentences = pltrdy_sentences(hyp);
    let ref_sentences = pltrdy_sentences(reference);
    if hyp_sentences.is_empty() || ref_sentences.is_empty() {
        // The package raises "Collections must contain at least 1 sentence."; scored 0 here.
        return Ok((0.0, 0.0, 0.0));
    }
    let words = |sentences: &[String]| -> std::collections::HashSet<String> {
        sentences
            .iter()
            .flat_map(|s| s.split(' ').map(str::to_owned))
            .collect()
    };
    let m = words(&ref_sentences).len() as f64;
    let n = words(&hyp_sentences).len() as f64;
    let mut union: std::collections::HashSet<&str> = std::collections::HashSet::new();
    for r in &ref_sentences {
        let rw: Vec<&str> = r.split(' ').collect();
        for h in &hyp_sentences {
            let hw: Vec<&str> = h.split(' ').collect();
            check_lcs(rw.len(), hw.len())?;
            union.extend(recon_lcs(&rw, &hw));
        }
    }
    let llcs = union.len() as f64;
    let r_lcs = llcs / m;
    let p_lcs = llcs / n;
    let f = 2.0 * ((p_lcs * r_lcs) / (p_lcs + r_lcs + 1e-8));
    Ok((f, p_lcs, r_lcs))
}

/// ROUGE-L of a corpus: per-sentence scores averaged over sentence pairs, ×100. A sentence pair
/// past [`MAX_LCS_CELLS`] word pairs is refused ([`MetricsError::SentenceTooLong`]).
///
/// # Example
/// ```
/// use signbot_metrics::text::{rouge_l, RougeConvention};
/// let hyp = ["a dog runs"];
/// let reference = ["the dog runs in the park"];
/// let f1 = rouge_l(&hyp, &reference, RougeConvention::RougeScore).unwrap();
/// assert!((f1.f - 44.44444444444444).abs() < 1e-9);
/// let soke = rouge_l(&hyp, &reference, RougeConvention::TfSeq2seq).unwrap();
/// assert!((soke.f - 37.037037037044435).abs() < 1e-9);
/// ```
pub fn rouge_l<H: AsRef<str>, R: AsRef<str>>(
    hypotheses: &[H],
    references: &[R],
    convention: RougeConvention,
) -> Result<RougeScore, MetricsError> {
    check_corpus(hypotheses.len(), references.len())?;
    let n = hypotheses.len() as f64;
    let (mut f, mut p, mut r) = (0.0, 0.0, 0.0);
    for (h, reference) in hypotheses.iter().zip(references) {
        let (fi, pi, ri) = rouge_pair(h.as_ref(), reference.as_ref(), convention)?;
        if convention == RougeConvention::Coco {
            // signjoey accumulates score / n_seq.
            f += fi / n;
            p += pi / n;
            r += ri / n;
        } else {
            f += fi;
            p += pi;
            r += ri;
        }
    }
    if convention != RougeConvention::Coco {
        f /= n;
        p /= n;
        r /= n;
    }
    Ok(RougeScore {
        convention,
        f: 100.0 * f,
        p: 100.0 * p,
        r: 100.0 * r,
    })
}

// ---------------------------------------------------------------------------------------------
// Both

/// BLEU-1…4 and ROUGE-L of a corpus under one named convention.
#[derive(Debug, Clone, PartialEq)]
pub struct TextScores {
    /// The named convention, when the parts come from one ([`text_metrics`]); `None` when they
    /// were chosen separately ([`text_metrics_with`]).
    pub convention: Option<TextConvention>,
    /// Word or character level.
    pub level: TextLevel,
    /// Number of sentence pairs.
    pub sentences: usize,
    /// BLEU-1…4.
    pub bleu: BleuScore,
    /// ROUGE-L.
    pub rouge_l: RougeScore,
}

impl TextScores {
    /// One string naming everything that determines the numbers.
    pub fn signature(&self) -> String {
        format!(
            "convention:{}|level:{}|bleu:{}|rouge:{}",
            self.convention.map_or("custom", TextConvention::name),
            self.level.name(),
            self.bleu.signature(),
            self.rouge_l.signature()
        )
    }
}

/// BLEU-1…4 and ROUGE-L under a named convention.
///
/// # Example
/// ```
/// use signbot_metrics::text::{text_metrics, TextConvention, TextLevel};
/// let hyp = ["am tag wechselhaft mit schauern im süden"];
/// let reference = ["am tag wechselhaft mit schauern vor allem im süden"];
/// let s = text_metrics(&hyp, &reference, TextConvention::Soke, TextLevel::Word).unwrap();
/// assert!((s.bleu.bleu[0] - 75.14772930752862).abs() < 1e-9);
/// assert!((s.rouge_l.f - 84.88805970147004).abs() < 1e-9);
/// assert!(s.signature().starts_with("convention:soke|level:word|"));
/// ```
pub fn text_metrics<H: AsRef<str>, R: AsRef<str>>(
    hypotheses: &[H],
    references: &[R],
    convention: TextConvention,
    level: TextLevel,
) -> Result<TextScores, MetricsError> {
    let mut scores = text_metrics_with(
        hypotheses,
        references,
        convention.bleu(),
        convention.rouge(),
        level,
    )?;
    scores.convention = Some(convention);
    Ok(scores)
}

/// BLEU-1…4 and ROUGE-L with the two conventions chosen separately.
pub fn text_metrics_with<H: AsRef<str>, R: AsRef<str>>(
    hypotheses: &[H],
    references: &[R],
    bleu_convention: BleuConvention,
    rouge_convention: RougeConvention,
    level: TextLevel,
) -> Result<TextScores, MetricsError> {
    check_corpus(hypotheses.len(), references.len())?;
    let hyps: Vec<String> = hypotheses.iter().map(|h| level.apply(h.as_ref())).collect();
    let refs: Vec<String> = references.iter().map(|r| level.apply(r.as_ref())).collect();
    Ok(TextScores {
        convention: None,
        level,
        sentences: hyps.len(),
        bleu: bleu(&hyps, &refs, bleu_convention)?,
        rouge_l: rouge_l(&hyps, &refs, rouge_convention)?,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokenize_13a_matches_hand_traced_mteval_rules() {
        assert_eq!(tokenize_13a("a.b"), "a . b");
        assert_eq!(tokenize_13a("1.5"), "1.5");
        assert_eq!(tokenize_13a("a, b"), "a , b");
        assert_eq!(tokenize_13a("x1,2y"), "x1,2y");
        assert_eq!(tokenize_13a("2019-2020"), "2019 - 2020");
        assert_eq!(tokenize_13a("well-known"), "well-known");
        assert_eq!(tokenize_13a("&quot;hi&quot; &amp;lt;"), "\" hi \" <");
        assert_eq!(tokenize_13a("<skipped>ok"), "ok");
        assert_eq!(tokenize_13a("rock'n'roll"), "rock'n'roll");
        assert_eq!(tokenize_13a("(a){b}[c]"), "( a ) { b } [ c ]");
        assert_eq!(tokenize_13a("..."), ". . .");
        assert_eq!(tokenize_13a("  "), "");
        assert_eq!(tokenize_13a("é,ü."), "é , ü .");
    }

    #[test]
    fn zh_tokenizer_quirk_range_covers_general_punctuation() {
        // U+2019 (’) falls in sacrebleu's mis-written range; U+2000 does not.
        assert!(is_zh_char('\u{2019}'));
        assert!(!is_zh_char('\u{2000}'));
        assert!(is_zh_char('\u{2a6d}'));
        assert!(!is_zh_char('\u{2a6e}'));
        assert_eq!(tokenize_zh("it’s"), "it ’ s");
    }

    #[test]
    fn empty_hypothesis_scores_zero_everywhere() {
        for c in BleuConvention::ALL {
            let b = bleu(&[""], &["the cat"], c).unwrap();
            assert_eq!(b.bleu, [0.0; 4], "{c}");
            assert_eq!(b.bp, 0.0);
            assert_eq!(b.stats.sys_len, 0);
        }
        for c in RougeConvention::ALL {
            let r = rouge_l(&[""], &["the cat"], c).unwrap();
            assert_eq!((r.f, r.p, r.r), (0.0, 0.0, 0.0), "{c}");
        }
    }

    #[test]
    fn zero_matches_smoothing_differs_between_versions() {
        let (h, r) = (["x y z"], ["a b c"]);
        let s26 = bleu(&h, &r, BleuConvention::Sacrebleu).unwrap();
        assert_eq!(s26.bleu, [0.0; 4]);
        assert_eq!(s26.precisions, [0.0; 4]);
        let slrt = bleu(&h, &r, BleuConvention::Slrt).unwrap();
        // 1.4.2 exp smoothing without the early stop: 100/(2·3), 100/(4·2), 100/(8·1).
        assert!((slrt.precisions[0] - 100.0 / 6.0).abs() < 1e-12);
        assert!((slrt.precisions[1] - 100.0 / 8.0).abs() < 1e-12);
        assert!((slrt.precisions[2] - 100.0 / 8.0).abs() < 1e-12);
        assert_eq!(slrt.precisions[3], 0.0);
        assert!((slrt.bleu[0] - 100.0 / 6.0).abs() < 1e-12);
        let sj = bleu(&h, &r, BleuConvention::Signjoey).unwrap();
        assert_eq!(sj.bleu, [0.0; 4]);
        for c in RougeConvention::ALL {
            assert_eq!(rouge_l(&h, &r, c).unwrap().f, 0.0, "{c}");
        }
    }

    #[test]
    fn identical_texts_score_100() {
        let t = ["the quick brown fox jumps"];
        for c in BleuConvention::ALL {
            let b = bleu(&t, &t, c).unwrap();
            for v in b.bleu {
                assert!((v - 100.0).abs() < 1e-9, "{c}: {v}");
            }
        }
        for c in RougeConvention::ALL {
            let f = rouge_l(&t, &t, c).unwrap().f;
            assert!((f - 100.0).abs() < 1e-5, "{c}: {f}");
        }
    }

    #[test]
    fn corpus_shape_errors() {
        assert_eq!(
            bleu(&["a"], &["a", "b"], BleuConvention::Sacrebleu),
            Err(MetricsError::LengthMismatch {
                hypotheses: 1,
                references: 2
            })
        );
        let none: [&str; 0] = [];
        assert_eq!(
            rouge_l(&none, &none, RougeConvention::Coco),
            Err(MetricsError::EmptyCorpus)
        );
    }

    #[test]
    fn names_round_trip() {
        for c in TextConvention::ALL {
            assert_eq!(c.name().parse::<TextConvention>(), Ok(c));
        }
        for c in BleuConvention::ALL {
            assert_eq!(c.to_string().parse::<BleuConvention>(), Ok(c));
        }
        for c in RougeConvention::ALL {
            assert_eq!(c.name().parse::<RougeConvention>(), Ok(c));
        }
        let e = "sacreblue".parse::<TextConvention>().unwrap_err();
        assert!(
            e.to_string().contains("sacrebleu, soke, signjoey, slrt"),
            "{e}"
        );
    }

    #[test]
    fn pltrdy_counts_distinct_words_and_splits_on_periods() {
        // ref words {the, cat, sat, on, mat} = 5, hyp {the, cat} = 2; the LCS reconstruction of
        // "the the the cat" against the reference is "the the" → union {the}.
        let r = rouge_l(
            &["the the the cat"],
            &["the cat sat on the mat"],
            RougeConvention::Pltrdy,
        )
        .unwrap();
        assert!((r.p - 50.0).abs() < 1e-9 && (r.r - 20.0).abs() < 1e-9);
        // Two hypothesis sentences: the union of their LCS words with the one reference.
        let r = rouge_l(&["a b. c d"], &["a b c d"], RougeConvention::Pltrdy).unwrap();
        assert!((r.p - 100.0).abs() < 1e-9 && (r.r - 100.0).abs() < 1e-9);
    }

    /// The package's own reconstruction on the full table (what `recon_lcs` replaced).
    fn recon_lcs_full_table<'a>(x: &[&'a str], y: &[&'a str]) -> Vec<&'a str> {
        let mut t = vec![vec![0usize; y.len() + 1]; x.len() + 1];
        for i in 1..=x.len() {
            for j in 1..=y.len() {
                t[i][j] = if x[i - 1] == y[j - 1] {
                    t[i - 1][j - 1] + 1
                } else {
                    t[i - 1][j].max(t[i][j - 1])
                };
            }
        }
        let (mut i, mut j) = (x.len(), y.len());
        let mut out = Vec::new();
        while i > 0 && j > 0 {
            if x[i - 1] == y[j - 1] {
                out.push(x[i - 1]);
                i -= 1;
                j -= 1;
            } else if t[i - 1][j] > t[i][j - 1] {
                i -= 1;
            } else {
                j -= 1;
            }
        }
        out.reverse();
        out
    }

    #[test]
    fn checkpointed_lcs_reconstruction_walks_the_full_tables_path() {
        // Small alphabets make many ties, where the tie-breaking shows.
        let alphabet = ["a", "b", "c", "d"];
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = |k: usize| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state % k as u64) as usize
        };
        for case in 0..400 {
            let (n, m) = (next(40), next(40));
            let sigma = 1 + case % alphabet.len();
            let x: Vec<&str> = (0..n).map(|_| alphabet[next(sigma)]).collect();
            let y: Vec<&str> = (0..m).map(|_| alphabet[next(sigma)]).collect();
            assert_eq!(
                recon_lcs(&x, &y),
                recon_lcs_full_table(&x, &y),
                "{x:?} / {y:?}"
            );
        }
    }
}
