//! The independent runs of a study in one process or spread over MPI ranks (the optional `mpi`
//! feature), with one job function for both: [`Ranks::map`] runs jobs `0..n` and returns
//! their results in job order, whatever the ranks.
//!
//! Over ranks, job `k` runs on rank `k mod p` (`msph::distributed::map_gather`: one run per
//! rank at a time) and its result travels as bytes ([`encode`]: its `serde` form in bincode,
//! every `f64` by its bits, so a gathered table is bit for bit the one the ranks computed).

use bincode::Options;
use serde::de::DeserializeOwned;
use serde::Serialize;

/// The binary format of the values that travel between ranks: bincode with fixed-width
/// little-endian integers, every `f64` as the 8 bytes of its bits (so NaN, `-0` and subnormals
/// come back bit for bit), and trailing bytes refused.
fn format() -> impl Options {
    bincode::DefaultOptions::new()
        .with_fixint_encoding()
        .with_little_endian()
        .reject_trailing_bytes()
}

/// The bytes of `x` (any `serde` value: a study's [`Row`](super::grid::Row), tuples,
/// `Result`s).
///
/// # Panics
/// If `x` cannot be serialised (a map with non-string keys would be; none of the study's
/// values is one).
pub fn encode<T: Serialize>(x: &T) -> Vec<u8> {
    format()
        .serialize(x)
        .expect("the study's values serialise to bincode")
}

/// The value of `bytes` (as [`encode`] wrote them); `None` if malformed or followed by more.
pub fn decode<T: DeserializeOwned>(bytes: &[u8]) -> Option<T> {
    format().deserialize(bytes).ok()
}

/// Where the independent runs of a study go.
#[derive(Clone, Copy)]
#[non_exhaustive]
pub enum Ranks<'a> {
    /// In this process, one after the other.
    Serial,
    /// Over the ranks of an MPI communicator, one run per rank at a time (`mpi` feature).
    #[cfg(feature = "mpi")]
    Mpi(&'a mpi::topology::SimpleCommunicator),
    #[doc(hidden)]
    _Lifetime(std::marker::PhantomData<&'a ()>),
}

impl Ranks<'_> {
    /// Runs `job(k)` for `k` in `0..n` and returns the results in job order. Over ranks every
    /// rank gets the whole table, each job having run once, on rank `k mod p`; every rank must
    /// call it (collective), and a job should encode its failure in `T` (a `Result`) rather
    /// than exit, so that every rank reaches the gather.
    pub fn map<T: Serialize + DeserializeOwned>(
        &self,
        n: usize,
        mut job: impl FnMut(usize) -> T,
    ) -> Vec<T> {
        match self {
            #[cfg(feature = "mpi")]
            Ranks::Mpi(comm) => msph::distributed::map_gather(*comm, n, |k| encode(&job(k)))
                .iter()
                .enumerate()
                .map(|(k, b)| {
                    decode(b).unwrap_or_else(|| panic!("job {k}: its result bytes do not decode"))
                })
                .collect(),
            _ => (0..n).map(&mut job).collect(),
        }
    }

    /// This process's rank (0 in one process).
    pub fn rank(&self) -> usize {
        match self {
            #[cfg(feature = "mpi")]
            Ranks::Mpi(comm) => {
                use mpi::traits::Communicator;
                comm.rank() as usize
            }
            _ => 0,
        }
    }

    /// The number of ranks (1 in one process).
    pub fn size(&self) -> usize {
        match self {
            #[cfg(feature = "mpi")]
            Ranks::Mpi(comm) => {
                use mpi::traits::Communicator;
                comm.size() as usize
            }
            _ => 1,
        }
    }

    /// Whether this is rank 0, the one that writes the study's output.
    pub fn is_root(&self) -> bool {
        self.rank() == 0
    }
}

#[cfg(test)]
mod tests {
    use super::super::grid::Row;
    use super::*;

    fn row() -> Row {
        Row {
            kind: "grid".into(),
            method: "msph".into(),
            particles: Some(442),
            p: None,
            kernel: Some("gaussian".into()),
            h_factor: Some(1.5),
            elastic_pair: Some("adjoint".into()),
            scheme: Some("dissipative".into()),
            rtol: 1e-7,
            t_asb_us: Some(60.392_912_345_678_9),
            eta0: Some(f64::NAN),
            eta0_t_us: Some(-0.0),
            eta0_y: Some(f64::INFINITY),
            // A NaN with a payload: its bits must survive, not only its NaN-ness.
            eta0_60: Some(f64::from_bits(0x7ff8_0000_dead_beef)),
            wall_s: f64::MIN_POSITIVE / 3.0,
            wave_speed: None,
            steps: 4438,
            rhs_calls: usize::MAX,
            failure: Some("stopped: é".into()),
        }
    }

    fn bits(r: &Row) -> Vec<u64> {
        [
            r.p,
            r.h_factor,
            Some(r.rtol),
            r.t_asb_us,
            r.eta0,
            r.eta0_t_us,
            r.eta0_y,
            r.eta0_60,
            Some(r.wall_s),
            r.wave_speed,
        ]
        .iter()
        .map(|x| x.map_or(u64::MAX, f64::to_bits))
        .collect()
    }

    /// A row comes back bit for bit (NaN with its payload, -0, infinities and subnormals
    /// included), and
    /// truncated or padded bytes are refused.
    #[test]
    fn rows_travel_exactly() {
        let r = row();
        let b = encode(&Ok::<Row, String>(r.clone()));
        let back: Result<Row, String> = decode(&b).unwrap();
        let back = back.unwrap();
        assert_eq!(bits(&back), bits(&r));
        assert_eq!((back.kind, back.failure), (r.kind, r.failure));
        assert_eq!((back.steps, back.rhs_calls), (r.steps, r.rhs_calls));
        assert!(decode::<Result<Row, String>>(&b[..b.len() - 1]).is_none());
        let mut padded = b.clone();
        padded.push(0);
        assert!(decode::<Result<Row, String>>(&padded).is_none());
        let e: Result<Row, String> = Err("bad layout".into());
        assert_eq!(decode::<Result<Row, String>>(&encode(&e)), Some(e));
    }

    #[test]
    fn serial_map_is_the_loop() {
        let squares = Ranks::Serial.map(5, |k| (k * k, Some(k as f64 / 3.0)));
        assert_eq!(squares[4], (16, Some(4.0 / 3.0)));
        assert_eq!((Ranks::Serial.rank(), Ranks::Serial.size()), (0, 1));
    }
}
