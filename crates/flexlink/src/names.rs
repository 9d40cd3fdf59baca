//! Enums that a scenario, a flag or a binding names by a word (`"zvd"`, `"prbs"`): one
//! table of words per enum and one parser, so that every refusal says the same thing —
//! what was given and every word accepted.

/// An enum whose variants are named by words.
pub trait Named: Copy + PartialEq + 'static {
    /// What the words name, for errors (`"shaper"`).
    const WHAT: &'static str;
    /// Every variant with its word, in the order errors list them.
    const NAMES: &'static [(Self, &'static str)];

    /// The variant's word.
    fn name(self) -> &'static str {
        Self::NAMES
            .iter()
            .find(|(v, _)| *v == self)
            .map_or("", |(_, n)| n)
    }
}

/// The variant `word` names, or why not (`unknown shaper "zw": expected "zv" or "zvd"`).
pub fn parse<T: Named>(word: &str) -> Result<T, String> {
    T::NAMES
        .iter()
        .find(|(_, n)| *n == word)
        .map(|(v, _)| *v)
        .ok_or_else(|| {
            format!(
                "unknown {} {word:?}: expected {}",
                T::WHAT,
                one_of(T::NAMES.iter().map(|(_, n)| *n))
            )
        })
}

/// `"a"`, `"a" or "b"`, `"a", "b" or "c"`.
pub fn one_of<'a>(words: impl Iterator<Item = &'a str>) -> String {
    let quoted: Vec<String> = words.map(|w| format!("{w:?}")).collect();
    match quoted.split_last() {
        None => String::new(),
        Some((last, [])) => last.clone(),
        Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
    }
}

/// Who reads an error, and so how the fields it names are spelled (`--windows` on the
/// command line, `windows=` in Python, `windows` in Rust).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Door {
    /// The Rust API: the request's field names (`range_s`).
    Rust,
    /// The command line: flags (`--range`).
    Cli,
    /// Python: keyword arguments (`fit_range=`).
    Python,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Clone, Copy, PartialEq)]
    enum Colour {
        Red,
        Green,
        Blue,
    }

    impl Named for Colour {
        const WHAT: &'static str = "colour";
        const NAMES: &'static [(Self, &'static str)] = &[
            (Colour::Red, "red"),
            (Colour::Green, "green"),
            (Colour::Blue, "blue"),
        ];
    }

    #[test]
    fn every_word_parses_to_its_variant_and_back() {
        for (v, n) in Colour::NAMES {
            assert_eq!(parse::<Colour>(n), Ok(*v));
            assert_eq!(v.name(), *n);
        }
    }

    #[test]
    fn a_wrong_word_lists_every_accepted_one() {
        assert_eq!(
            parse::<Colour>("rouge").unwrap_err(),
            "unknown colour \"rouge\": expected \"red\", \"green\" or \"blue\""
        );
        assert_eq!(one_of(["a"].into_iter()), "\"a\"");
        assert_eq!(one_of(["a", "b"].into_iter()), "\"a\" or \"b\"");
    }
}
