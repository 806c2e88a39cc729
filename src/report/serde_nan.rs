//! `#[serde(with = "crate::report::serde_nan")]` for an `f64` that may be undefined (a
//! residual statistic over no samples): written as JSON `null` (as serde_json writes a
//! non-finite number anyway) and read back from `null` as `f64::NAN`; [`vec`] does the same
//! for each element of a `Vec<f64>` (the binned residual means, NaN for an empty bin).

use serde::{Deserialize, Deserializer, Serializer};

/// Finite: the number; otherwise `null`.
pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
    if v.is_finite() {
        s.serialize_f64(*v)
    } else {
        s.serialize_none()
    }
}

/// `null`: `f64::NAN`.
pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

/// The same for each element of a `Vec<f64>`.
pub mod vec {
    use serde::ser::SerializeSeq;
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &[f64], s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(v.len()))?;
        for x in v {
            seq.serialize_element(&x.is_finite().then_some(*x))?;
        }
        seq.end()
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
        let v = Vec::<Option<f64>>::deserialize(d)?;
        Ok(v.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect())
    }
}

#[cfg(test)]
mod tests {
    #[derive(serde::Serialize, serde::Deserialize, Debug)]
    struct D {
        #[serde(with = "super")]
        z: f64,
        #[serde(with = "super::vec")]
        bins: Vec<f64>,
    }

    #[test]
    fn nan_round_trips_through_null() {
        let s = serde_json::to_string(&D {
            z: f64::NAN,
            bins: vec![1.5, f64::NAN],
        })
        .unwrap();
        assert_eq!(s, r#"{"z":null,"bins":[1.5,null]}"#);
        let d: D = serde_json::from_str(&s).unwrap();
        assert!(d.z.is_nan() && d.bins[0] == 1.5 && d.bins[1].is_nan());
    }
}
