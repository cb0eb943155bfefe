//! Reading back the numbers JSON cannot hold. serde_json writes a NaN or infinite `f64` as
//! `null` (a coefficient whose standard deviation the data do not give, a held-out NRMSE of a
//! replay that diverged); a report read back must turn that `null` into NaN again rather than
//! refuse the file. `#[serde(deserialize_with = "nullable::read")]` on a field of any of the
//! shapes below (f64, arrays and vectors of them, maps to them, pairs) reads `null` as NaN at
//! every level.

use serde::{Deserialize, Deserializer};
use std::collections::BTreeMap;

/// A value whose `f64`s may have been written as `null`.
pub trait Nullable: Sized {
    /// The same shape with `Option<f64>` for each `f64`.
    type Raw: for<'de> Deserialize<'de>;
    /// `None` becomes NaN.
    fn from_raw(raw: Self::Raw) -> Self;
}

impl Nullable for f64 {
    type Raw = Option<f64>;
    fn from_raw(raw: Option<f64>) -> f64 {
        raw.unwrap_or(f64::NAN)
    }
}

impl<T: Nullable> Nullable for Vec<T> {
    type Raw = Vec<T::Raw>;
    fn from_raw(raw: Self::Raw) -> Self {
        raw.into_iter().map(T::from_raw).collect()
    }
}

impl<T: Nullable> Nullable for [T; 2] {
    type Raw = [T::Raw; 2];
    fn from_raw(raw: Self::Raw) -> Self {
        raw.map(T::from_raw)
    }
}

impl<T: Nullable> Nullable for BTreeMap<String, T> {
    type Raw = BTreeMap<String, T::Raw>;
    fn from_raw(raw: Self::Raw) -> Self {
        raw.into_iter().map(|(k, v)| (k, T::from_raw(v))).collect()
    }
}

impl<T: Nullable> Nullable for (String, T) {
    type Raw = (String, T::Raw);
    fn from_raw((k, v): Self::Raw) -> Self {
        (k, T::from_raw(v))
    }
}

/// Reads a [`Nullable`] field, `null` as NaN.
pub fn read<'de, D: Deserializer<'de>, T: Nullable>(d: D) -> Result<T, D::Error> {
    T::Raw::deserialize(d).map(T::from_raw)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[derive(Deserialize)]
    struct Doc {
        #[serde(deserialize_with = "read")]
        x: f64,
        #[serde(deserialize_with = "read")]
        m: Vec<Vec<f64>>,
        #[serde(deserialize_with = "read")]
        by: BTreeMap<String, BTreeMap<String, f64>>,
        #[serde(deserialize_with = "read")]
        pairs: Vec<(String, f64)>,
    }

    /// What serde_json writes for NaN and infinity (`null`) reads back as NaN at every level;
    /// finite numbers come back bit for bit.
    #[test]
    fn nulls_read_back_as_nan() {
        let text = serde_json::json!({
            "x": f64::NAN,
            "m": [[1.0, f64::INFINITY], [0.1]],
            "by": {"a": {"u": f64::NAN, "v": 2.5}},
            "pairs": [["k", f64::NAN], ["j", -3.0]],
        })
        .to_string();
        assert!(text.contains("null"), "{text}");
        let d: Doc = serde_json::from_str(&text).unwrap();
        assert!(d.x.is_nan());
        assert_eq!(d.m[0][0], 1.0);
        assert!(d.m[0][1].is_nan());
        assert_eq!(d.m[1], vec![0.1]);
        assert!(d.by["a"]["u"].is_nan());
        assert_eq!(d.by["a"]["v"], 2.5);
        assert!(d.pairs[0].1.is_nan());
        assert_eq!(d.pairs[1], ("j".to_string(), -3.0));
    }
}
