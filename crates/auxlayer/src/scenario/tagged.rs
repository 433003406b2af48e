//! Sections selected by `kind` (`[trigger]`, `[attack]`, `[dynamics]`): their
//! deserializer, and how its errors carry the key inside the section to the message
//! that names it.

/// Deserializes a section selected by `kind` so that errors name the field inside it.
macro_rules! tagged_section {
    ($enum:ident, [$($name:literal => $variant:ident($ty:ty)),* $(,)?], [$($unit:literal => $uvariant:ident),* $(,)?]) => {
        impl<'de> serde::Deserialize<'de> for $enum {
            fn deserialize<D: serde::Deserializer<'de>>(de: D) -> std::result::Result<Self, D::Error> {
                use serde::de::Error as _;
                use $crate::scenario::tagged::{nested_error, FIELD_MARK};
                let mut table = <toml::Table as serde::Deserialize>::deserialize(de)?;
                let names: &[&str] = &[$($unit,)* $($name,)*];
                let expected = names.iter().map(|n| format!("\"{n}\"")).collect::<Vec<_>>().join(", ");
                let kind = match table.remove("kind") {
                    Some(toml::Value::String(k)) => k,
                    Some(other) => return Err(D::Error::custom(format!("{FIELD_MARK}kind{FIELD_MARK}{other}: expected one of {expected}"))),
                    None => return Err(D::Error::custom(format!("missing `kind`: expected one of {expected}"))),
                };
                match kind.as_str() {
                    $($unit => match table.keys().next() {
                        Some(k) => Err(D::Error::custom(format!("{FIELD_MARK}{k}{FIELD_MARK}unknown field: kind = \"{}\" takes no other keys", $unit))),
                        None => Ok($enum::$uvariant),
                    },)*
                    $($name => serde_path_to_error::deserialize::<_, $ty>(toml::Value::Table(table))
                        .map($enum::$variant)
                        .map_err(|e| D::Error::custom(nested_error(e))),)*
                    other => Err(D::Error::custom(format!("{FIELD_MARK}kind{FIELD_MARK}unknown kind \"{other}\": expected one of {expected}"))),
                }
            }
        }
    };
}

pub(super) use tagged_section;

/// Separates a nested key path from its message inside a custom serde error.
pub(super) const FIELD_MARK: char = '\u{1f}';

pub(super) fn nested_error(e: serde_path_to_error::Error<toml::de::Error>) -> String {
    let path = e.path().to_string();
    format!(
        "{FIELD_MARK}{path}{FIELD_MARK}{}",
        clean_message(&e.into_inner().to_string())
    )
}

/// The first line of a TOML deserializer message (it appends "in `key`" lines of its own).
pub(super) fn clean_message(m: &str) -> String {
    let m = m.lines().next().unwrap_or("").trim();
    // serde names Rust types; a scenario's reader knows TOML's.
    let mut out = m.to_string();
    for (rust, words) in [
        ("expected f64", "expected a number"),
        ("expected f32", "expected a number"),
        ("expected usize", "expected a whole number >= 0"),
        ("expected u64", "expected a whole number >= 0"),
        ("expected u32", "expected a whole number >= 0"),
        ("expected i64", "expected a whole number"),
        ("expected a boolean", "expected true or false"),
    ] {
        if let Some(k) = out.find(rust) {
            let end = k + rust.len();
            // Only the whole word (`expected f64`, not `expected f64s`).
            if !out[end..].starts_with(|c: char| c.is_ascii_alphanumeric()) {
                out.replace_range(k..end, words);
            }
        }
    }
    // A Rust type's name where TOML wants a table (a section, an inline table).
    for (rust, words) in [
        (
            "expected internally tagged enum Generator",
            "expected a table like { kind = \"ring\", agents = 10 }",
        ),
        (
            "expected internally tagged enum ",
            "expected a table with a `kind` key",
        ),
        ("expected struct ", "expected a table"),
        ("expected a map", "expected a table"),
    ] {
        if let Some(k) = out.find(rust) {
            // The type's name after the words, up to the end of the word.
            let name_end = out[k + rust.len()..]
                .find(|c: char| !c.is_ascii_alphanumeric())
                .map_or(out.len(), |i| k + rust.len() + i);
            let end = if rust.ends_with(' ') {
                name_end
            } else {
                k + rust.len()
            };
            out.replace_range(k..end, words);
            break;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::clean_message;

    #[test]
    fn a_message_names_toml_s_kinds_of_value_not_rust_s_types() {
        assert_eq!(
            clean_message(
                "invalid type: string \"ring\", expected internally tagged enum Generator"
            ),
            "invalid type: string \"ring\", expected a table like { kind = \"ring\", agents = 10 }"
        );
        assert_eq!(
            clean_message("invalid type: string \"x\", expected struct SolverFile"),
            "invalid type: string \"x\", expected a table"
        );
        assert_eq!(
            clean_message("invalid type: string \"dynamic\", expected a map"),
            "invalid type: string \"dynamic\", expected a table"
        );
        assert_eq!(
            clean_message("invalid type: string \"a\", expected f64"),
            "invalid type: string \"a\", expected a number"
        );
    }
}
