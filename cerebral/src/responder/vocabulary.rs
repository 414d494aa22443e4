//! The words the robot can sign, and the check of a reply against them.

use std::collections::BTreeSet;
use std::fmt;
use std::sync::Arc;

/// The longest phrase (in words) asked of a predicate [`Vocabulary`] ("thank you", "how much",
/// "ice cream" are one sign each in many lexicons).
pub const PREDICATE_MAX_PHRASE_WORDS: usize = 3;

/// A shared test of whether a normalized word or phrase can be signed (see [`Vocabulary`]).
pub type WordPredicate = Arc<dyn Fn(&str) -> bool + Send + Sync>;

/// Splits text into the words the vocabulary is checked on: lower-cased runs of letters and digits.
///
/// An apostrophe between letters stays in the word (`don't`, `’` is read as `'`), a `.` or `,`
/// between digits stays in the number (`2.50`, `1,000`); every other character separates words.
///
/// # Example
///
/// ```
/// use signbot_cerebral::responder::words;
///
/// assert_eq!(words("Hello! That's 2.50, please."), ["hello", "that's", "2.50", "please"]);
/// ```
pub fn words(text: &str) -> Vec<String> {
    let chars: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut current = String::new();
    for (i, &c) in chars.iter().enumerate() {
        let prev = if i > 0 {
            chars.get(i - 1).copied()
        } else {
            None
        };
        let next = chars.get(i + 1).copied();
        if c.is_alphanumeric() {
            current.extend(c.to_lowercase());
            continue;
        }
        let between = |pred: fn(char) -> bool| {
            !current.is_empty() && prev.is_some_and(pred) && next.is_some_and(pred)
        };
        if (c == '\'' || c == '’') && between(char::is_alphabetic) {
            current.push('\'');
        } else if (c == '.' || c == ',') && between(|d| d.is_ascii_digit()) {
            current.push(c);
        } else if !current.is_empty() {
            out.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        out.push(current);
    }
    out
}

/// The words (and multi-word phrases) the robot can sign; anything else is fingerspelled.
///
/// Either a list of words (then the chat responder's prompt names them) or a predicate (the
/// lexicon decides, e.g. with its own lemmatization; the prompt can then only ask for plain
/// words). Entries and queries are normalized by [`words`]: lower case, punctuation dropped, a
/// phrase's words joined by one space.
///
/// # Example
///
/// ```
/// use signbot_cerebral::responder::Vocabulary;
///
/// let vocabulary = Vocabulary::from_words(["hello", "Thank you", "milk", "want"]);
/// assert!(vocabulary.contains("thank you"));
/// assert_eq!(vocabulary.unknown_words("Thank you! You want oat milk?"), ["you", "oat"]);
///
/// // A lexicon that knows every number too:
/// let lexicon = Vocabulary::from_predicate(|w: &str| w == "milk" || w.parse::<f64>().is_ok());
/// assert_eq!(lexicon.unknown_words("Milk is 2.50 euros"), ["is", "euros"]);
/// ```
#[derive(Clone)]
pub struct Vocabulary {
    words: Option<Arc<BTreeSet<String>>>,
    predicate: Option<WordPredicate>,
    max_phrase_words: usize,
}

impl Vocabulary {
    /// A vocabulary of these words and phrases (normalized by [`words`]; empty entries dropped).
    pub fn from_words<I, S>(entries: I) -> Self
    where
        I: IntoIterator<Item = S>,
        S: AsRef<str>,
    {
        let mut set = BTreeSet::new();
        let mut max_phrase_words = 1;
        for entry in entries {
            let parts = words(entry.as_ref());
            if parts.is_empty() {
                continue;
            }
            max_phrase_words = max_phrase_words.max(parts.len());
            set.insert(parts.join(" "));
        }
        Self {
            words: Some(Arc::new(set)),
            predicate: None,
            max_phrase_words,
        }
    }

    /// A vocabulary decided by `contains`, asked about normalized words and phrases of up to
    /// [`PREDICATE_MAX_PHRASE_WORDS`] words.
    pub fn from_predicate<F>(contains: F) -> Self
    where
        F: Fn(&str) -> bool + Send + Sync + 'static,
    {
        Self::from_shared_predicate(Arc::new(contains))
    }

    /// [`Vocabulary::from_predicate`] with a predicate that is already shared (e.g. the lexicon's).
    pub fn from_shared_predicate(contains: WordPredicate) -> Self {
        Self {
            words: None,
            predicate: Some(contains),
            max_phrase_words: PREDICATE_MAX_PHRASE_WORDS,
        }
    }

    /// Every word is known (no check, no rephrasing, nothing fingerspelled on that account).
    pub fn unrestricted() -> Self {
        Self::from_predicate(|_| true)
    }

    /// The listed words and phrases, when the vocabulary is a list.
    pub fn entries(&self) -> Option<&BTreeSet<String>> {
        self.words.as_deref()
    }

    /// Whether `word` (a word or a phrase, in any case) can be signed.
    pub fn contains(&self, word: &str) -> bool {
        let normalized = words(word).join(" ");
        !normalized.is_empty() && self.contains_normalized(&normalized)
    }

    fn contains_normalized(&self, normalized: &str) -> bool {
        match (&self.words, &self.predicate) {
            (Some(set), _) => set.contains(normalized),
            (None, Some(predicate)) => predicate(normalized),
            (None, None) => false,
        }
    }

    /// The words of `text` that are not in the vocabulary (each once, in order of appearance).
    ///
    /// Phrases are matched greedily, longest first: with "thank you" in the vocabulary, "thank
    /// you" is known even if "you" alone is not.
    pub fn unknown_words(&self, text: &str) -> Vec<String> {
        let tokens = words(text);
        let mut unknown: Vec<String> = Vec::new();
        // Each once, in order of appearance (a set: a list search was quadratic in them).
        let mut seen: std::collections::HashSet<&str> = std::collections::HashSet::new();
        let mut i = 0;
        while i < tokens.len() {
            let longest = self.max_phrase_words.min(tokens.len() - i);
            let matched = (1..=longest)
                .rev()
                .find(|&n| self.contains_normalized(&tokens[i..i + n].join(" ")));
            match matched {
                Some(n) => i += n,
                None => {
                    if seen.insert(tokens[i].as_str()) {
                        unknown.push(tokens[i].clone());
                    }
                    i += 1;
                }
            }
        }
        unknown
    }
}

impl fmt::Debug for Vocabulary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.words {
            Some(set) => f
                .debug_struct("Vocabulary")
                .field("entries", &set.len())
                .field("max_phrase_words", &self.max_phrase_words)
                .finish(),
            None => f
                .debug_struct("Vocabulary")
                .field("predicate", &"<fn>")
                .field("max_phrase_words", &self.max_phrase_words)
                .finish(),
        }
    }
}

impl From<BTreeSet<String>> for Vocabulary {
    fn from(set: BTreeSet<String>) -> Self {
        Self::from_words(set)
    }
}

impl From<WordPredicate> for Vocabulary {
    fn from(predicate: WordPredicate) -> Self {
        Self::from_shared_predicate(predicate)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_split_and_keep_contractions_and_numbers() {
        assert_eq!(
            words("  It’s 1,000 — or 3.5?  Ok... bye-bye"),
            ["it's", "1,000", "or", "3.5", "ok", "bye", "bye"]
        );
        assert_eq!(words("'quoted' end."), ["quoted", "end"]);
        assert_eq!(words("2. Then"), ["2", "then"]);
        assert!(words(" ?! ").is_empty());
    }

    #[test]
    fn phrases_match_longest_first() {
        let v = Vocabulary::from_words(["thank you", "thank", "how much", "milk"]);
        assert_eq!(
            v.unknown_words("Thank you. How much milk?"),
            Vec::<String>::new()
        );
        assert_eq!(v.unknown_words("thank much"), ["much"]);
        assert_eq!(v.unknown_words("you you thank"), ["you"]);
        assert!(!v.contains(""));
        assert!(v.contains("THANK-YOU"));
    }

    #[test]
    fn predicate_is_asked_normalized_phrases() {
        let v = Vocabulary::from_predicate(|w| w == "ice cream" || w == "want");
        assert_eq!(v.unknown_words("Want ICE cream, Bob?"), ["bob"]);
        assert!(Vocabulary::unrestricted()
            .unknown_words("anything at all")
            .is_empty());
    }
}
