//! A choice read from the run file: one of a domain enum's spellings (its
//! serde derive, the one place they are written), or an unknown spelling
//! kept so that validation can name the key, the value and the allowed
//! spellings in one line (serde alone would say "unknown variant" without the
//! key).

use serde::Deserialize;
use serde::de::{self, DeserializeOwned, Deserializer, IntoDeserializer};

use super::ConfigError;

/// A choice as the file spells it: a unit enum (`pinion_hand = "right"`) or
/// an enum tagged by `kind` (a `[[fault]]` table).
#[derive(Debug, Clone, PartialEq)]
pub enum Spelling<T> {
    Known(T),
    /// A spelling `T` does not have, as written.
    Unknown(String),
}

impl<'de, T: DeserializeOwned> Deserialize<'de> for Spelling<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let v = toml::Value::deserialize(d)?;
        let name = match &v {
            toml::Value::String(s) => Some(s.as_str()),
            toml::Value::Table(t) => t.get(TAG).and_then(toml::Value::as_str),
            // Neither: say what a string would have been given instead.
            _ => {
                return Err(de::Error::custom(match String::deserialize(v) {
                    Err(e) => super::toml_message(&e),
                    Ok(_) => "expected a string".into(),
                }));
            }
        };
        if let Some(name) = name
            && !spellings::<T>().contains(&name)
        {
            return Ok(Spelling::Unknown(name.to_string()));
        }
        T::deserialize(v)
            .map(Spelling::Known)
            .map_err(|e| de::Error::custom(super::toml_message(&e)))
    }
}

/// The key that tags a table's kind.
const TAG: &str = "kind";

/// The spellings `T`'s `Deserialize` accepts, in declaration order, read from
/// the derive itself: `T` is given a spelling no enum has, and the list comes
/// back in serde's `unknown_variant` error.
pub fn spellings<T: DeserializeOwned>() -> &'static [&'static str] {
    const NONE: &str = "\u{0}";
    let unit = T::deserialize(IntoDeserializer::<Expected>::into_deserializer(NONE));
    if let Err(Expected(Some(list))) = unit {
        return list;
    }
    let tagged = T::deserialize(de::value::MapDeserializer::<_, Expected>::new(
        std::iter::once((TAG, NONE)),
    ));
    match tagged {
        Err(Expected(Some(list))) => list,
        _ => &[],
    }
}

/// The error type of [`spellings`]: it keeps the `expected` list of an unknown variant.
#[derive(Debug)]
struct Expected(Option<&'static [&'static str]>);

impl std::fmt::Display for Expected {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "expected one of {:?}", self.0.unwrap_or_default())
    }
}

impl std::error::Error for Expected {}

impl de::Error for Expected {
    fn custom<M: std::fmt::Display>(_: M) -> Self {
        Expected(None)
    }
    fn unknown_variant(_: &str, expected: &'static [&'static str]) -> Self {
        Expected(Some(expected))
    }
}

/// How the allowed spellings are listed after the value.
#[derive(Debug, Clone, Copy)]
pub enum Listed {
    /// `must be "a", "b" or "c"`.
    MustBe,
    /// `allowed: "a", "b", "c"`.
    Allowed,
}

/// `"a", "b" or "c"` / `"a", "b", "c"`.
fn list(names: &[&str], how: Listed) -> String {
    let quoted: Vec<String> = names.iter().map(|n| format!("\"{n}\"")).collect();
    match (how, quoted.split_last()) {
        (Listed::MustBe, Some((last, rest))) if !rest.is_empty() => {
            format!("must be {} or {last}", rest.join(", "))
        }
        (Listed::MustBe, _) => format!("must be {}", quoted.join(", ")),
        (Listed::Allowed, _) => format!("allowed: {}", quoted.join(", ")),
    }
}

impl<T: DeserializeOwned> Spelling<T> {
    /// The choice, or the one-line error naming `key`, the spelling and the
    /// allowed ones.
    pub fn get(&self, key: &str, how: Listed) -> Result<T, ConfigError>
    where
        T: Copy,
    {
        self.known(key, how).copied()
    }

    /// [`Spelling::get`] by reference.
    pub fn known(&self, key: &str, how: Listed) -> Result<&T, ConfigError> {
        match self {
            Spelling::Known(t) => Ok(t),
            Spelling::Unknown(s) => Err(ConfigError::range(
                key,
                format!("\"{s}\""),
                &list(spellings::<T>(), how),
            )),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{DynamicModel, SolverName};
    use crate::gear::fault::CrackFront;

    #[test]
    fn spellings_come_from_the_derive() {
        assert_eq!(
            spellings::<DynamicModel>(),
            ["torsional", "lateral-torsional-axial", "single-dof"]
        );
        assert_eq!(spellings::<SolverName>(), ["rk4", "dormand-prince"]);
        assert_eq!(
            spellings::<super::super::RawFault>(),
            ["breakage", "crack", "spall", "wear"]
        );
    }

    /// The message for the unknown spelling `value` of a `T` at `key`.
    fn refusal<T: DeserializeOwned + Copy + std::fmt::Debug>(
        value: &str,
        key: &str,
        how: Listed,
    ) -> String {
        let e = Spelling::<T>::Unknown(value.into())
            .get(key, how)
            .unwrap_err();
        e.to_string()
    }

    #[test]
    fn an_unknown_spelling_names_the_key_the_value_and_every_allowed_one() {
        assert_eq!(
            refusal::<CrackFront>("wavy", "fault[0].crack_front", Listed::MustBe),
            "config: `fault[0].crack_front` = \"wavy\": must be \"uniform\", \"linear\" or \"parabolic\""
        );
        assert_eq!(
            refusal::<SolverName>("euler", "dynamics.solver", Listed::Allowed),
            "config: `dynamics.solver` = \"euler\": allowed: \"rk4\", \"dormand-prince\""
        );
    }
}
