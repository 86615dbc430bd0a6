//! The format version every artifact carries (`"schema_version": "1.0"`), so that a reader
//! knows what it reads: a reader accepts every file of its own major version (an older minor
//! lacks fields that have defaults, a newer one adds fields it ignores), and refuses another
//! major with a message naming both. A file without a version predates versioning and reads
//! as the first version.

use std::fmt;

use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// The format version `MAJOR.MINOR` of an artifact; the type's parameters are the version this
/// build writes and reads. Its `Default` is that version.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct FormatVersion<const MAJOR: u32, const MINOR: u32>;

impl<const MAJOR: u32, const MINOR: u32> FormatVersion<MAJOR, MINOR> {
    /// The version this build writes.
    pub const CURRENT: Self = Self;
}

impl<const MAJOR: u32, const MINOR: u32> fmt::Display for FormatVersion<MAJOR, MINOR> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{MAJOR}.{MINOR}")
    }
}

impl<const MAJOR: u32, const MINOR: u32> Serialize for FormatVersion<MAJOR, MINOR> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.collect_str(self)
    }
}

impl<'de, const MAJOR: u32, const MINOR: u32> Deserialize<'de> for FormatVersion<MAJOR, MINOR> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let text = String::deserialize(d)?;
        let major = parse(&text).ok_or_else(|| {
            serde::de::Error::custom(format!("schema_version {text:?} is not a version \"MAJOR.MINOR\""))
        })?;
        if major != MAJOR {
            return Err(serde::de::Error::custom(format!(
                "schema_version {text} is not readable by this mcplan, which reads {MAJOR}.x"
            )));
        }
        Ok(Self)
    }
}

/// The major version of `"MAJOR.MINOR"`.
fn parse(text: &str) -> Option<u32> {
    let (major, minor) = text.split_once('.')?;
    minor.parse::<u32>().ok()?;
    major.parse().ok()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Debug, Serialize, Deserialize)]
    struct File {
        #[serde(default)]
        schema_version: FormatVersion<1, 2>,
        x: f64,
    }

    #[test]
    fn same_major_reads_other_majors_are_refused() {
        let written = serde_json::to_string(&File {
            schema_version: FormatVersion,
            x: 1.0,
        })
        .unwrap();
        assert_eq!(written, r#"{"schema_version":"1.2","x":1.0}"#);
        for ok in [
            r#"{"schema_version":"1.0","x":1}"#,
            r#"{"schema_version":"1.7","x":1}"#,
            r#"{"x":1}"#,
        ] {
            assert!(serde_json::from_str::<File>(ok).is_ok(), "{ok}");
        }
        let e = serde_json::from_str::<File>(r#"{"schema_version":"2.0","x":1}"#).unwrap_err();
        assert!(
            e.to_string()
                .contains("schema_version 2.0 is not readable by this mcplan, which reads 1.x"),
            "{e}"
        );
        for bad in [r#""one""#, r#""1""#, r#""1.x""#, "1.0"] {
            let text = format!(r#"{{"schema_version":{bad},"x":1}}"#);
            assert!(serde_json::from_str::<File>(&text).is_err(), "{text}");
        }
    }
}
