//! What every stage's configuration parser shares: the error of a key whose value is
//! refused, the checks that make one, and the "did you mean" for a misspelt key.
//!
//! Each stage owns the TOML table it is configured by (`XxxToml`, deserialised with
//! serde, unknown keys refused) and turns it into its SI configuration, naming keys
//! relative to its own table; the scenario ([`crate::scenario`]) composes the tables,
//! prefixes the keys with the table's name ([`Invalid::under`]) and adds the file.

use nalgebra::Vector3;

/// A key whose value is refused: the key (dotted, relative to the table that was
/// parsed), the value as found and what is accepted.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("{key} = {value}: expected {expected}")]
pub struct Invalid {
    /// Dotted key.
    pub key: String,
    /// The value found.
    pub value: String,
    /// What is accepted.
    pub expected: String,
}

impl Invalid {
    /// A refused `key` = `value`, with what is `expected`.
    pub fn new(key: &str, value: impl Into<String>, expected: impl Into<String>) -> Self {
        Self {
            key: key.to_string(),
            value: value.into(),
            expected: expected.into(),
        }
    }

    /// The same error with its key inside `table` (`duration_s` → `profile.duration_s`).
    pub fn under(self, table: &str) -> Self {
        Self {
            key: format!("{table}.{}", self.key),
            ..self
        }
    }
}

/// `v` if it is finite and > 0.
pub fn positive(key: &str, v: f64) -> Result<f64, Invalid> {
    if v.is_finite() && v > 0.0 {
        Ok(v)
    } else {
        Err(Invalid::new(key, v.to_string(), "a finite number > 0"))
    }
}

/// `v` if it is finite and ≥ 0.
pub fn non_negative(key: &str, v: f64) -> Result<f64, Invalid> {
    if v.is_finite() && v >= 0.0 {
        Ok(v)
    } else {
        Err(Invalid::new(key, v.to_string(), "a finite number ≥ 0"))
    }
}

/// Three finite numbers, times `to_si`.
pub fn finite3(key: &str, v: [f64; 3], to_si: f64) -> Result<Vector3<f64>, Invalid> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(Vector3::from(v) * to_si)
    } else {
        Err(Invalid::new(key, format!("{v:?}"), "three finite numbers"))
    }
}

/// One line for a TOML error in `text` (the file's text, when the error came from
/// parsing it): `line L, column C (`the line`): what toml says`, with a suggestion for a
/// near-miss key; toml's own message spans several lines with a drawn snippet.
pub fn toml_error(text: Option<&str>, e: &toml::de::Error) -> String {
    let message = suggest(e.message().split_whitespace().collect::<Vec<_>>().join(" "));
    let place = text.zip(e.span()).map(|(text, span)| {
        let before = &text[..span.start.min(text.len())];
        let line = before.matches('\n').count() + 1;
        let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        let source = text.lines().nth(line - 1).unwrap_or("").trim();
        format!("line {line}, column {column} (`{source}`): ")
    });
    place.unwrap_or_default() + &message
}

/// Adds "did you mean `x`?" to serde's "unknown field `y`, expected one of `a`, `b`".
fn suggest(message: String) -> String {
    let Some(rest) = message.split("unknown field `").nth(1) else {
        return message;
    };
    let Some((unknown, expected)) = rest.split_once('`') else {
        return message;
    };
    let best = expected
        .split('`')
        .skip(1)
        .step_by(2)
        .map(|candidate| (strsim::damerau_levenshtein(unknown, candidate), candidate))
        .min();
    match best {
        Some((distance, candidate)) if distance <= 3 => {
            format!("{}; did you mean `{candidate}`?", message.trim_end())
        }
        _ => message,
    }
}

/// Deserialises exactly `N` numbers, for `#[serde(deserialize_with = "config::numbers")]`:
/// serde's fixed arrays take the first `N` of a longer TOML array and drop the rest,
/// so `[1, 2, 3, 4]` where three belong was accepted silently.
pub fn numbers<'de, D, const N: usize>(d: D) -> Result<[f64; N], D::Error>
where
    D: serde::Deserializer<'de>,
{
    exactly(<Vec<f64> as serde::Deserialize>::deserialize(d)?)
}

/// [`numbers`] for an optional key (with `#[serde(default)]`).
pub fn maybe_numbers<'de, D, const N: usize>(d: D) -> Result<Option<[f64; N]>, D::Error>
where
    D: serde::Deserializer<'de>,
{
    exactly(<Vec<f64> as serde::Deserialize>::deserialize(d)?).map(Some)
}

/// Deserialises exactly `N` rows of exactly `N` numbers.
pub fn square<'de, D, const N: usize>(d: D) -> Result<[[f64; N]; N], D::Error>
where
    D: serde::Deserializer<'de>,
{
    let rows = <Vec<Vec<f64>> as serde::Deserialize>::deserialize(d)?;
    let rows: Vec<[f64; N]> = rows
        .into_iter()
        .map(exactly)
        .collect::<Result<_, D::Error>>()?;
    rows.try_into().map_err(|rows: Vec<[f64; N]>| {
        serde::de::Error::invalid_length(rows.len(), &format!("{N} rows of {N} numbers").as_str())
    })
}

fn exactly<E: serde::de::Error, const N: usize>(v: Vec<f64>) -> Result<[f64; N], E> {
    v.try_into()
        .map_err(|v: Vec<f64>| E::invalid_length(v.len(), &format!("{N} numbers").as_str()))
}
