//! Exact serialisation of the integrators' floating-point state: every `f64` of a
//! [`BdfState`](super::BdfState) or [`RadauState`](super::RadauState) is written as the
//! `u64` of its IEEE 754 bit pattern (`f64::to_bits`), so that it survives any serde format bit
//! for bit, NaN and infinities included. (A text format writes an `f64` as its shortest decimal
//! form, which `serde_json` without its `float_roundtrip` feature may read back one unit in the
//! last place off; JSON has no NaN or infinity at all.) Used through
//! `#[serde(with = "crate::ode::serde_bits")]` on the fields.

use serde::de::DeserializeOwned;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// A floating-point field and the integer form it is serialised as.
pub(crate) trait Bits: Sized {
    /// The bit patterns.
    type Repr: Serialize + DeserializeOwned;
    /// The value as bit patterns.
    fn to_repr(&self) -> Self::Repr;
    /// The value from its bit patterns.
    fn from_repr(r: Self::Repr) -> Self;
}

impl Bits for f64 {
    type Repr = u64;
    fn to_repr(&self) -> u64 {
        self.to_bits()
    }
    fn from_repr(r: u64) -> Self {
        f64::from_bits(r)
    }
}

impl<T: Bits> Bits for Vec<T> {
    type Repr = Vec<T::Repr>;
    fn to_repr(&self) -> Self::Repr {
        self.iter().map(Bits::to_repr).collect()
    }
    fn from_repr(r: Self::Repr) -> Self {
        r.into_iter().map(T::from_repr).collect()
    }
}

impl Bits for [f64; 6] {
    type Repr = [u64; 6];
    fn to_repr(&self) -> [u64; 6] {
        self.map(f64::to_bits)
    }
    fn from_repr(r: [u64; 6]) -> Self {
        r.map(f64::from_bits)
    }
}

/// Serialises a field as its bit patterns.
pub(crate) fn serialize<T: Bits, S: Serializer>(v: &T, s: S) -> Result<S::Ok, S::Error> {
    v.to_repr().serialize(s)
}

/// Deserialises a field from its bit patterns.
pub(crate) fn deserialize<'de, T: Bits, D: Deserializer<'de>>(d: D) -> Result<T, D::Error> {
    T::Repr::deserialize(d).map(T::from_repr)
}
