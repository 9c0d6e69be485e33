//! The halo exchange: before a mat-vec, each rank receives the values of the columns it uses
//! but does not own, from their owners, by point-to-point messages with those ranks only.

use super::{agree, all_to_all_v, Result};
use crate::error::MsphError;
use mpi::traits::*;
use std::ops::Range;

/// Who sends which owned values to whom, and where the received values go.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct HaloExchange {
    /// Per rank sent to: the rank and the owned positions whose values it gets, in its order.
    sends: Vec<(usize, Vec<usize>)>,
    /// Per rank received from: the rank and the range of the halo buffer its values fill.
    recvs: Vec<(usize, Range<usize>)>,
}

impl HaloExchange {
    /// The plan for a rank that owns the (increasing) global indices `owned` and needs the
    /// values of `halo`, pairs `(owner rank, global index)` sorted, one per halo slot. Collective.
    ///
    /// # Errors
    /// [`MsphError::BadParameter`] naming a requested index that its supposed owner does not own.
    pub fn new<C: Communicator>(
        comm: &C,
        owned: &[usize],
        halo: &[(usize, usize)],
    ) -> Result<Self> {
        let size = comm.size() as usize;
        let mut ask: Vec<Vec<u64>> = vec![Vec::new(); size];
        let mut recvs: Vec<(usize, Range<usize>)> = Vec::new();
        for (k, &(r, g)) in halo.iter().enumerate() {
            ask[r].push(g as u64);
            match recvs.last_mut() {
                Some((rr, range)) if *rr == r => range.end = k + 1,
                _ => recvs.push((r, k..k + 1)),
            }
        }
        let (asked, counts) = all_to_all_v(comm, &ask);
        let mut sends = Vec::new();
        let mut at = 0;
        let mut bad = None;
        for (r, &c) in counts.iter().enumerate() {
            if c == 0 {
                continue;
            }
            let idx: Vec<usize> = asked[at..at + c]
                .iter()
                .map(|&g| {
                    owned.binary_search(&(g as usize)).unwrap_or_else(|_| {
                        bad.get_or_insert(g as usize);
                        0
                    })
                })
                .collect();
            sends.push((r, idx));
            at += c;
        }
        let check = match bad {
            Some(g) => Err(MsphError::BadParameter {
                name: "halo column (global index)",
                value: g as f64,
                why: "requested from a rank that does not own it; check the owner of each column",
            }),
            None => Ok(()),
        };
        agree(comm, "the halo exchange plan", check)?;
        Ok(Self { sends, recvs })
    }

    /// Receives the halo values into `halo` (one per slot) and sends this rank's `owned` values
    /// to the ranks that use them. Collective over the ranks of the plan.
    pub fn exchange<C: Communicator>(&self, comm: &C, owned: &[f64], halo: &mut [f64]) {
        self.exchange_while(comm, owned, halo, || ());
    }

    /// [`Self::exchange`], running `work` while the messages are in flight (the rows that need
    /// no halo value, to hide the exchange's latency). Collective.
    pub fn exchange_while<C: Communicator, R>(
        &self,
        comm: &C,
        owned: &[f64],
        halo: &mut [f64],
        work: impl FnOnce() -> R,
    ) -> R {
        let packed: Vec<Vec<f64>> = self
            .sends
            .iter()
            .map(|(_, idx)| idx.iter().map(|&i| owned[i]).collect())
            .collect();
        mpi::request::scope(|scope| {
            let mut reqs = Vec::with_capacity(self.sends.len() + self.recvs.len());
            // The ranges are consecutive and cover the halo buffer, in order.
            let mut rest: &mut [f64] = halo;
            for (r, range) in &self.recvs {
                let (head, tail) = std::mem::take(&mut rest).split_at_mut(range.len());
                rest = tail;
                let p = comm.process_at_rank(*r as i32);
                reqs.push(p.immediate_receive_into(scope, head));
            }
            for ((r, _), buf) in self.sends.iter().zip(&packed) {
                let p = comm.process_at_rank(*r as i32);
                reqs.push(p.immediate_send(scope, &buf[..]));
            }
            let out = work();
            for q in reqs {
                q.wait();
            }
            out
        })
    }

    /// Ranks this rank receives from.
    pub fn sources(&self) -> usize {
        self.recvs.len()
    }
    /// Ranks this rank sends to.
    pub fn destinations(&self) -> usize {
        self.sends.len()
    }
    /// Values received per exchange.
    pub fn received(&self) -> usize {
        self.recvs.iter().map(|(_, r)| r.len()).sum()
    }
    /// Values sent per exchange.
    pub fn sent(&self) -> usize {
        self.sends.iter().map(|(_, i)| i.len()).sum()
    }
}
