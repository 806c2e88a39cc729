//! `#[serde(with = "crate::report::serde_inf")]` for an `f64` that may be infinite (deep
//! water): written as JSON `null` (as serde_json writes non-finite numbers anyway) and read
//! back from `null` as `f64::INFINITY`.

use serde::{Deserialize, Deserializer};

/// Finite: the number; otherwise `null` (as [`super::serde_nan`] writes it).
pub use super::serde_nan::serialize;

/// `null`: `f64::INFINITY`.
pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::INFINITY))
}

#[cfg(test)]
mod tests {
    #[derive(serde::Serialize, serde::Deserialize, PartialEq, Debug)]
    struct D {
        #[serde(with = "super")]
        depth_m: f64,
    }

    #[test]
    fn infinity_round_trips_through_null() {
        let s = serde_json::to_string(&D {
            depth_m: f64::INFINITY,
        })
        .unwrap();
        assert_eq!(s, r#"{"depth_m":null}"#);
        assert_eq!(
            serde_json::from_str::<D>(&s).unwrap().depth_m,
            f64::INFINITY
        );
        let s = serde_json::to_string(&D { depth_m: 20.5 }).unwrap();
        assert_eq!(serde_json::from_str::<D>(&s).unwrap(), D { depth_m: 20.5 });
    }
}
