//! The independent runs of a study in one process or spread over MPI ranks (the optional `mpi`
//! feature), with one job function for both: [`Ranks::map`] runs jobs `0..n` and returns
//! their results in job order, whatever the ranks.
//!
//! Over ranks, job `k` runs on rank `k mod p` (`msph::distributed::map_gather`: one run per
//! rank at a time) and its result travels as bytes ([`Wire`]: every `f64` by its bits, so a
//! gathered table is bit for bit the one the ranks computed).

use super::grid::Row;

/// A value that travels between ranks as bytes, exactly (`f64` by its bits).
pub trait Wire: Sized {
    /// Appends the value's bytes to `out`.
    fn put(&self, out: &mut Vec<u8>);
    /// Reads a value from the front of `input` and advances it; `None` if malformed.
    fn take(input: &mut &[u8]) -> Option<Self>;
}

/// The bytes of `x`.
pub fn encode<T: Wire>(x: &T) -> Vec<u8> {
    let mut out = Vec::new();
    x.put(&mut out);
    out
}

/// The value of `bytes` (as [`encode`] wrote them); `None` if malformed or followed by more.
pub fn decode<T: Wire>(mut bytes: &[u8]) -> Option<T> {
    let x = T::take(&mut bytes)?;
    bytes.is_empty().then_some(x)
}

fn take_n<'a>(input: &mut &'a [u8], n: usize) -> Option<&'a [u8]> {
    if input.len() < n {
        return None;
    }
    let (head, tail) = input.split_at(n);
    *input = tail;
    Some(head)
}

impl Wire for u64 {
    fn put(&self, out: &mut Vec<u8>) {
        out.extend(self.to_le_bytes());
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        Some(u64::from_le_bytes(take_n(input, 8)?.try_into().ok()?))
    }
}

impl Wire for usize {
    fn put(&self, out: &mut Vec<u8>) {
        (*self as u64).put(out);
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        usize::try_from(u64::take(input)?).ok()
    }
}

impl Wire for f64 {
    fn put(&self, out: &mut Vec<u8>) {
        self.to_bits().put(out);
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        Some(f64::from_bits(u64::take(input)?))
    }
}

impl Wire for String {
    fn put(&self, out: &mut Vec<u8>) {
        self.len().put(out);
        out.extend(self.as_bytes());
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        let n = usize::take(input)?;
        String::from_utf8(take_n(input, n)?.to_vec()).ok()
    }
}

impl<T: Wire> Wire for Option<T> {
    fn put(&self, out: &mut Vec<u8>) {
        match self {
            None => out.push(0),
            Some(x) => {
                out.push(1);
                x.put(out);
            }
        }
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        match take_n(input, 1)?[0] {
            0 => Some(None),
            1 => Some(Some(T::take(input)?)),
            _ => None,
        }
    }
}

impl<T: Wire, E: Wire> Wire for Result<T, E> {
    fn put(&self, out: &mut Vec<u8>) {
        match self {
            Ok(x) => {
                out.push(0);
                x.put(out);
            }
            Err(e) => {
                out.push(1);
                e.put(out);
            }
        }
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        match take_n(input, 1)?[0] {
            0 => Some(Ok(T::take(input)?)),
            1 => Some(Err(E::take(input)?)),
            _ => None,
        }
    }
}

impl<A: Wire, B: Wire> Wire for (A, B) {
    fn put(&self, out: &mut Vec<u8>) {
        self.0.put(out);
        self.1.put(out);
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        Some((A::take(input)?, B::take(input)?))
    }
}

impl<A: Wire, B: Wire, C: Wire> Wire for (A, B, C) {
    fn put(&self, out: &mut Vec<u8>) {
        self.0.put(out);
        self.1.put(out);
        self.2.put(out);
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        Some((A::take(input)?, B::take(input)?, C::take(input)?))
    }
}

impl Wire for Row {
    fn put(&self, out: &mut Vec<u8>) {
        // Destructured, so that a new field fails to compile here until it travels too.
        let Row {
            kind,
            method,
            particles,
            p,
            kernel,
            h_factor,
            elastic_pair,
            scheme,
            rtol,
            t_asb_us,
            eta0,
            eta0_t_us,
            eta0_y,
            eta0_60,
            wall_s,
            wave_speed,
            steps,
            rhs_calls,
            failure,
        } = self;
        kind.put(out);
        method.put(out);
        particles.put(out);
        p.put(out);
        kernel.put(out);
        h_factor.put(out);
        elastic_pair.put(out);
        scheme.put(out);
        rtol.put(out);
        t_asb_us.put(out);
        eta0.put(out);
        eta0_t_us.put(out);
        eta0_y.put(out);
        eta0_60.put(out);
        wall_s.put(out);
        wave_speed.put(out);
        steps.put(out);
        rhs_calls.put(out);
        failure.put(out);
    }
    fn take(input: &mut &[u8]) -> Option<Self> {
        let kind = Wire::take(input)?;
        let method = Wire::take(input)?;
        let particles = Wire::take(input)?;
        let p = Wire::take(input)?;
        let kernel = Wire::take(input)?;
        let h_factor = Wire::take(input)?;
        let elastic_pair = Wire::take(input)?;
        let scheme = Wire::take(input)?;
        let rtol = Wire::take(input)?;
        let t_asb_us = Wire::take(input)?;
        let eta0 = Wire::take(input)?;
        let eta0_t_us = Wire::take(input)?;
        let eta0_y = Wire::take(input)?;
        let eta0_60 = Wire::take(input)?;
        let wall_s = Wire::take(input)?;
        let wave_speed = Wire::take(input)?;
        let steps = Wire::take(input)?;
        let rhs_calls = Wire::take(input)?;
        let failure = Wire::take(input)?;
        Some(Row {
            kind,
            method,
            particles,
            p,
            kernel,
            h_factor,
            elastic_pair,
            scheme,
            rtol,
            t_asb_us,
            eta0,
            eta0_t_us,
            eta0_y,
            eta0_60,
            wall_s,
            wave_speed,
            steps,
            rhs_calls,
            failure,
        })
    }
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
    pub fn map<T: Wire>(&self, n: usize, mut job: impl FnMut(usize) -> T) -> Vec<T> {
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
            eta0_60: Some(1.0 / 3.0),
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

    /// A row comes back bit for bit (NaN, -0, infinities and subnormals included), and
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
