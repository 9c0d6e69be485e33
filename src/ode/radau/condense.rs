//! Static condensation of local unknowns in the Newton systems of Radau IIA.
//!
//! Unknowns whose row and column of the Jacobian pattern each hold at most
//! [`RadauOptions::condense_max_entries`](super::RadauOptions::condense_max_entries) entries
//! (in a particle model: internal variables that only their own particle's equations see,
//! such as a hardening variable or an accumulated plastic strain) are grouped into blocks by
//! their mutual couplings (blocks of at most [`MAX_BLOCK`] unknowns; larger groups are kept)
//! and eliminated exactly. With the partition into kept unknowns `G` and local blocks `L`, the
//! iteration matrix `M = σ I - κ J` (real: `σ = 1`, `κ = γ`; complex: `σ = α + i β`, `κ = 1`)
//! is solved through its Schur complement
//!
//! `S = M_GG - M_GL M_LL^{-1} M_LG = σ I - κ J_eff`,  `J_eff = J_GG + κ J_GL M_LL^{-1} J_LG`,
//!
//! with `M_LL` block diagonal (each block inverted densely), so only the smaller `S` is
//! factorised: `y_L = M_LL^{-1} b_L`, `S x_G = b_G - M_GL y_L`, `x_L = M_LL^{-1}(b_L - M_LG x_G)`.
//! The solution is the same as the full solve's up to round-off; only the cost changes (the
//! fill of `S` is the pattern of `J_GG` joined with `J_GL J_LG`, no wider when the local blocks
//! couple to their own particle only).

pub(super) use crate::ode::linsolve::LuScalar as Scalar;
use crate::sparse::SparsityPattern;

/// The largest local block eliminated.
pub(super) const MAX_BLOCK: usize = 8;

/// The partition of the unknowns and the positions of the Jacobian's entries in its parts.
#[derive(Clone, Debug)]
pub(super) struct Partition {
    /// The kept unknowns `G`, in order (index in `S` -> unknown).
    pub(super) kept: Vec<usize>,
    /// The local blocks (unknowns).
    blocks: Ragged<usize>,
    /// The pattern of `S` (on `G`).
    pub(super) s_pattern: SparsityPattern,
    /// `(Jacobian entry, position in S)` of the `G x G` entries.
    gg: Vec<(usize, usize)>,
    /// Per block: `(Jacobian entry, local row, local column)` of its `L x L` entries.
    ll: Ragged<(usize, usize, usize)>,
    /// Per block: `(Jacobian entry, row in G, local column)` of the entries in its columns.
    gl: Ragged<(usize, usize, usize)>,
    /// Per block: `(Jacobian entry, local row, column in G)` of the entries in its rows.
    lg: Ragged<(usize, usize, usize)>,
    /// Per block: the position in `S` of `(gl[a].row, lg[b].col)` at `a * lg.len() + b`.
    fill: Ragged<usize>,
}

impl Partition {
    /// The partition of the `n` unknowns of a Jacobian of `pattern`, eliminating the unknowns
    /// whose row and column hold at most `max_entries` entries (module docs); `None` when
    /// none qualifies.
    pub(super) fn detect(pattern: &SparsityPattern, max_entries: usize) -> Option<Self> {
        let n = pattern.nrows();
        if max_entries == 0 || n == 0 {
            return None;
        }
        let (local, blocks) = local_blocks(pattern, max_entries)?;
        let kept: Vec<usize> = (0..n).filter(|&j| !local[j]).collect();
        let mut g_of = vec![usize::MAX; n];
        for (g, &j) in kept.iter().enumerate() {
            g_of[j] = g;
        }
        let mut block_of = vec![(usize::MAX, 0usize); n];
        for (id, b) in blocks.iter().enumerate() {
            for (l, &j) in b.iter().enumerate() {
                block_of[j] = (id, l);
            }
        }
        let nb = blocks.len();
        let (mut ll, mut gl, mut lg) = (
            vec![Vec::new(); nb],
            vec![Vec::new(); nb],
            vec![Vec::new(); nb],
        );
        let mut rows_g: Vec<Vec<usize>> = vec![Vec::new(); kept.len()];
        let mut gg_entries = Vec::new();
        for i in 0..n {
            for (k, &j) in pattern.row_range(i).zip(pattern.row(i)) {
                match (local[i], local[j]) {
                    (false, false) => {
                        rows_g[g_of[i]].push(g_of[j]);
                        gg_entries.push((k, g_of[i], g_of[j]));
                    }
                    (true, true) => {
                        let (b, r) = block_of[i];
                        let (bj, c) = block_of[j];
                        debug_assert_eq!(b, bj, "entries between local unknowns lie in a block");
                        ll[b].push((k, r, c));
                    }
                    (false, true) => {
                        let (b, c) = block_of[j];
                        gl[b].push((k, g_of[i], c));
                    }
                    (true, false) => {
                        let (b, r) = block_of[i];
                        lg[b].push((k, r, g_of[j]));
                    }
                }
            }
        }
        for b in 0..nb {
            for &(_, r, _) in &gl[b] {
                for &(_, _, c) in &lg[b] {
                    rows_g[r].push(c);
                }
            }
        }
        let s_pattern = SparsityPattern::from_rows(
            kept.len(),
            rows_g.into_iter().map(|mut r| {
                r.sort_unstable();
                r.dedup();
                r
            }),
        )?;
        let at = |r: usize, c: usize| s_pattern.find(r, c).expect("entry of S's pattern");
        let gg = gg_entries.iter().map(|&(k, r, c)| (k, at(r, c))).collect();
        let fill: Vec<Vec<usize>> = (0..nb)
            .map(|b| {
                gl[b]
                    .iter()
                    .flat_map(|&(_, r, _)| lg[b].iter().map(move |&(_, _, c)| (r, c)))
                    .map(|(r, c)| at(r, c))
                    .collect()
            })
            .collect();
        Some(Self {
            kept,
            blocks: Ragged::new(blocks),
            s_pattern,
            gg,
            ll: Ragged::new(ll),
            gl: Ragged::new(gl),
            lg: Ragged::new(lg),
            fill: Ragged::new(fill),
        })
    }

    /// Number of eliminated unknowns.
    pub(super) fn eliminated(&self) -> usize {
        self.blocks.data.len()
    }
}

/// A list of lists in two flat arrays (list `b` is `data[ptr[b]..ptr[b + 1]]`), so that the
/// block loops of the condensation walk contiguous memory.
#[derive(Clone, Debug, Default)]
pub(super) struct Ragged<T> {
    ptr: Vec<usize>,
    data: Vec<T>,
}

impl<T: Clone> Ragged<T> {
    fn new(lists: Vec<Vec<T>>) -> Self {
        let mut ptr = Vec::with_capacity(lists.len() + 1);
        ptr.push(0);
        let mut data = Vec::new();
        for l in lists {
            data.extend(l);
            ptr.push(data.len());
        }
        Self { ptr, data }
    }
    /// Lists of the lengths of `self`'s, filled with `v`.
    fn like<U: Clone>(&self, v: U) -> Ragged<U> {
        Ragged {
            ptr: self.ptr.clone(),
            data: vec![v; self.data.len()],
        }
    }
    /// Lists of the squares of the lengths of `self`'s, filled with `v`.
    fn squares<U: Clone>(&self, v: U) -> Ragged<U> {
        let lists = (0..self.len()).map(|b| vec![v.clone(); self[b].len().pow(2)]);
        Ragged::new(lists.collect())
    }
}

impl<T> Ragged<T> {
    /// Number of lists.
    fn len(&self) -> usize {
        self.ptr.len() - 1
    }
}

impl<T> std::ops::Index<usize> for Ragged<T> {
    type Output = [T];
    #[inline]
    fn index(&self, b: usize) -> &[T] {
        &self.data[self.ptr[b]..self.ptr[b + 1]]
    }
}

impl<T> std::ops::IndexMut<usize> for Ragged<T> {
    #[inline]
    fn index_mut(&mut self, b: usize) -> &mut [T] {
        &mut self.data[self.ptr[b]..self.ptr[b + 1]]
    }
}

/// Which unknowns are local (row and column of at most `max_entries` entries) and their
/// blocks, the connected components of their mutual couplings of at most [`MAX_BLOCK`]
/// unknowns (larger groups are kept); `None` when there is no block.
fn local_blocks(
    pattern: &SparsityPattern,
    max_entries: usize,
) -> Option<(Vec<bool>, Vec<Vec<usize>>)> {
    let n = pattern.nrows();
    let mut cols: Vec<Vec<usize>> = vec![Vec::new(); n];
    for i in 0..n {
        for &j in pattern.row(i) {
            cols[j].push(i);
        }
    }
    let mut local: Vec<bool> = (0..n)
        .map(|j| pattern.row(j).len() <= max_entries && cols[j].len() <= max_entries)
        .collect();
    // Blocks: connected components of the local unknowns through their mutual entries.
    let mut block_of = vec![usize::MAX; n];
    let mut blocks: Vec<Vec<usize>> = Vec::new();
    for start in 0..n {
        if !local[start] || block_of[start] != usize::MAX {
            continue;
        }
        let id = blocks.len();
        let mut members = vec![start];
        block_of[start] = id;
        let mut k = 0;
        while k < members.len() {
            let i = members[k];
            k += 1;
            // Neighbours through row i and through column i.
            for &j in pattern.row(i).iter().chain(&cols[i]) {
                if local[j] && block_of[j] == usize::MAX {
                    block_of[j] = id;
                    members.push(j);
                }
            }
        }
        blocks.push(members);
    }
    // Groups too large to invert densely stay in G.
    for b in &blocks {
        if b.len() > MAX_BLOCK {
            for &j in b {
                local[j] = false;
            }
        }
    }
    blocks.retain(|b| b.len() <= MAX_BLOCK);
    if blocks.is_empty() {
        return None;
    }
    for b in &mut blocks {
        b.sort_unstable();
    }
    Some((local, blocks))
}

/// The numeric part: the inverted local blocks and `κ J` on the coupling entries, for one
/// factorisation of `σ I - κ J`.
#[derive(Clone, Debug)]
pub(super) struct Condensed<T: Scalar> {
    /// Per block: `M_BB^{-1}`, row-major.
    inv: Ragged<T>,
    /// `κ J` on the entries of `gl` and `lg`, block by block.
    kgl: Ragged<f64>,
    klg: Ragged<f64>,
    /// Scratch: `b_G` in planes (the imaginary one empty for a real matrix).
    bg_re: Vec<f64>,
    bg_im: Vec<f64>,
}

impl<T: Scalar> Condensed<T> {
    pub(super) fn new(p: &Partition) -> Self {
        Self {
            inv: p.blocks.squares(T::default()),
            kgl: p.gl.like(0.0),
            klg: p.lg.like(0.0),
            bg_re: vec![0.0; p.kept.len()],
            bg_im: vec![0.0; if T::PLANES == 2 { p.kept.len() } else { 0 }],
        }
    }

    /// Inverts the local blocks of `σ I - κ J` and writes `J_eff` (module docs) in the order of
    /// [`Partition::s_pattern`] into `j_eff`.
    pub(super) fn factor(
        &mut self,
        p: &Partition,
        sigma: T,
        kappa: f64,
        jac: &[f64],
        j_eff: &mut [T],
    ) -> Result<(), String> {
        j_eff.fill(T::default());
        for &(k, s) in &p.gg {
            j_eff[s] += T::real(jac[k]);
        }
        for b in 0..p.blocks.len() {
            let block = &p.blocks[b];
            let m = block.len();
            let a = &mut self.inv[b];
            a.fill(T::default());
            for l in 0..m {
                a[l * m + l] = sigma;
            }
            for &(k, r, c) in &p.ll[b] {
                a[r * m + c] -= T::real(kappa * jac[k]);
            }
            invert(a, m).map_err(|l| {
                format!(
                    "singular local block (unknown {}) of the condensed iteration matrix",
                    block[l]
                )
            })?;
            for (v, &(k, _, _)) in self.kgl[b].iter_mut().zip(&p.gl[b]) {
                *v = kappa * jac[k];
            }
            for (v, &(k, _, _)) in self.klg[b].iter_mut().zip(&p.lg[b]) {
                *v = kappa * jac[k];
            }
            // J_eff += κ J_GL M_BB^{-1} J_LG = (κ J_GL) M_BB^{-1} (κ J_LG) / κ.
            let nlg = p.lg[b].len();
            for (ia, &(_, _, ca)) in p.gl[b].iter().enumerate() {
                for (ib, &(_, rb, _)) in p.lg[b].iter().enumerate() {
                    let v = a[ca * m + rb] * T::real(self.kgl[b][ia] * self.klg[b][ib] / kappa);
                    j_eff[p.fill[b][ia * nlg + ib]] += v;
                }
            }
        }
        Ok(())
    }

    /// Solves `M x = b` in place, `b` in planes (`re`, and `im` for a complex matrix; empty
    /// for a real one), with `solve_s` solving `S x_G = b_G` in place, in planes too.
    pub(super) fn solve(
        &mut self,
        p: &Partition,
        re: &mut [f64],
        im: &mut [f64],
        solve_s: impl FnOnce(&mut [f64], &mut [f64]),
    ) {
        let (gr, gi) = (&mut self.bg_re, &mut self.bg_im);
        for (g, &j) in p.kept.iter().enumerate() {
            T::load(re, im, j).store(gr, gi, g);
        }
        // b_G - M_GL M_LL^{-1} b_L, with M_GL = -κ J_GL.
        for bi in 0..p.blocks.len() {
            let block = &p.blocks[bi];
            let y = apply_inverse(&self.inv[bi], block, re, im);
            for (&(_, r, c), &kj) in p.gl[bi].iter().zip(&self.kgl[bi]) {
                (T::load(gr, gi, r) + T::real(kj) * y[c]).store(gr, gi, r);
            }
        }
        solve_s(gr, gi);
        for (g, &j) in p.kept.iter().enumerate() {
            T::load(gr, gi, g).store(re, im, j);
        }
        // x_L = M_LL^{-1} (b_L - M_LG x_G), with M_LG = -κ J_LG.
        for bi in 0..p.blocks.len() {
            let block = &p.blocks[bi];
            for (&(_, r, c), &kj) in p.lg[bi].iter().zip(&self.klg[bi]) {
                let j = block[r];
                (T::load(re, im, j) + T::real(kj) * T::load(gr, gi, c)).store(re, im, j);
            }
            let y = apply_inverse(&self.inv[bi], block, re, im);
            for (&j, &v) in block.iter().zip(&y) {
                v.store(re, im, j);
            }
        }
    }
}

/// `M_BB^{-1} b_B` of a block (its inverse `inv`, row-major, and its unknowns `block`), `b` in
/// planes.
#[inline]
fn apply_inverse<T: Scalar>(inv: &[T], block: &[usize], re: &[f64], im: &[f64]) -> [T; MAX_BLOCK] {
    let m = block.len();
    let mut y = [T::default(); MAX_BLOCK];
    for (r, yr) in y.iter_mut().enumerate().take(m) {
        let row = &inv[r * m..(r + 1) * m];
        let mut s = T::default();
        for (&arc, &j) in row.iter().zip(block) {
            s += arc * T::load(re, im, j);
        }
        *yr = s;
    }
    y
}

/// Inverts the `m x m` row-major `a` in place (Gauss-Jordan with partial pivoting); fails
/// with the column of a zero pivot.
fn invert<T: Scalar>(a: &mut [T], m: usize) -> Result<(), usize> {
    let mut inv = [T::default(); MAX_BLOCK * MAX_BLOCK];
    let inv = &mut inv[..m * m];
    for l in 0..m {
        inv[l * m + l] = T::real(1.0);
    }
    for c in 0..m {
        let p = (c..m)
            .max_by(|&x, &y| a[x * m + c].modulus().total_cmp(&a[y * m + c].modulus()))
            .expect("a row");
        let piv = a[p * m + c];
        if piv.modulus() == 0.0 || !piv.modulus().is_finite() {
            return Err(c);
        }
        if p != c {
            for k in 0..m {
                a.swap(p * m + k, c * m + k);
                inv.swap(p * m + k, c * m + k);
            }
        }
        let d = T::real(1.0) / piv;
        for k in 0..m {
            a[c * m + k] = a[c * m + k] * d;
            inv[c * m + k] = inv[c * m + k] * d;
        }
        for r in 0..m {
            if r != c {
                let f = a[r * m + c];
                for k in 0..m {
                    let (ack, ick) = (a[c * m + k], inv[c * m + k]);
                    a[r * m + k] -= f * ack;
                    inv[r * m + k] -= f * ick;
                }
            }
        }
    }
    a.copy_from_slice(inv);
    Ok(())
}
