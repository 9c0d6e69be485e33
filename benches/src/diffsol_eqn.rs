//! An msph [`OdeSystem`] seen by diffsol: the right-hand side, the analytic Jacobian and its
//! sparsity pattern handed to diffsol's solvers unchanged, so that both crates integrate the
//! same equations with the same Jacobian information (diffsol fills its matrix from the
//! system's own analytic values, never by its colouring of Jacobian-vector products).
//!
//! Dense systems (no pattern) use diffsol's `FaerMat` with `FaerLU`, sparse ones its
//! `FaerSparseMat` (column-major) with `FaerSparseLU`: the entry at CSC position `k` is the
//! system's value at CSR position `csc_to_csr[k]`.

use diffsol::matrix::sparsity::MatrixSparsity;
use diffsol::{
    ConstantOp, FaerContext, FaerMat, FaerSparseMat, FaerVec, Matrix, NonLinearOp,
    NonLinearOpJacobian, OdeBuilder, OdeEquations, OdeEquationsRef, OdeSolverProblem, Op,
    UnitCallable, Vector,
};
use msph::ode::OdeSystem;
use msph::sparse::SparsityPattern;
use std::cell::{Cell, RefCell};

/// How the Jacobian values of an msph system (row-major dense, or CSR on its pattern) go into
/// a diffsol matrix type.
pub trait JacobianFill: Matrix<T = f64, V = FaerVec<f64>, C = FaerContext> + 'static {
    /// The diffsol sparsity of `pattern` (`None` for a dense matrix) and the map from the
    /// matrix's value positions to the system's.
    fn sparsity_of(
        n: usize,
        pattern: Option<&SparsityPattern>,
    ) -> (Option<Self::Sparsity>, Vec<usize>);
    /// Writes the system's values `vals` into `m` through the map of [`Self::sparsity_of`].
    fn fill(m: &mut Self, n: usize, vals: &[f64], map: &[usize]);
}

impl JacobianFill for FaerSparseMat<f64> {
    fn sparsity_of(
        n: usize,
        pattern: Option<&SparsityPattern>,
    ) -> (Option<Self::Sparsity>, Vec<usize>) {
        let p = pattern.expect("a sparse diffsol matrix needs the system's pattern");
        let mut idx = Vec::with_capacity(p.nnz());
        for i in 0..n {
            for &j in p.row(i) {
                idx.push((i, j));
            }
        }
        let s = <Self::Sparsity as MatrixSparsity<Self>>::try_from_indices(n, n, idx)
            .expect("the pattern is a valid sparsity");
        let (col_ptr, row_idx) = (s.col_ptr(), s.row_idx());
        let mut map = Vec::with_capacity(row_idx.len());
        for j in 0..n {
            for &i in &row_idx[col_ptr[j]..col_ptr[j + 1]] {
                map.push(p.find(i, j).expect("every CSC entry is in the pattern"));
            }
        }
        (Some(s), map)
    }
    fn fill(m: &mut Self, _n: usize, vals: &[f64], map: &[usize]) {
        for block in m.inner_mut() {
            for (v, &k) in block.val_mut().iter_mut().zip(map) {
                *v = vals[k];
            }
        }
    }
}

impl JacobianFill for FaerMat<f64> {
    fn sparsity_of(
        _n: usize,
        pattern: Option<&SparsityPattern>,
    ) -> (Option<Self::Sparsity>, Vec<usize>) {
        assert!(
            pattern.is_none(),
            "a dense diffsol matrix takes a system without a pattern"
        );
        (None, Vec::new())
    }
    fn fill(m: &mut Self, n: usize, vals: &[f64], _map: &[usize]) {
        let a = m.inner_mut();
        for i in 0..n {
            for j in 0..n {
                a[(i, j)] = vals[i * n + j];
            }
        }
    }
}

/// An msph system as diffsol equations `y' = f(t, y)`, `y(0) = y0`, with call counters.
pub struct MsphEqn<M: JacobianFill, S: OdeSystem + 'static> {
    sys: RefCell<S>,
    n: usize,
    y0: Vec<f64>,
    pattern: Option<SparsityPattern>,
    sparsity: Option<M::Sparsity>,
    map: Vec<usize>,
    vals: RefCell<Vec<f64>>,
    ctx: FaerContext,
    /// Right-hand-side evaluations.
    pub rhs_calls: Cell<usize>,
    /// Jacobian evaluations.
    pub jac_evals: Cell<usize>,
}

impl<M: JacobianFill, S: OdeSystem + 'static> MsphEqn<M, S> {
    /// The equations of `sys` from `y0`.
    ///
    /// # Panics
    /// If the matrix type does not fit the system (a sparse matrix without a pattern, a dense
    /// one with).
    pub fn new(sys: S, y0: &[f64]) -> Self {
        let n = sys.len();
        let pattern = sys.jacobian_pattern();
        let (sparsity, map) = M::sparsity_of(n, pattern.as_ref());
        let nvals = pattern.as_ref().map_or(n * n, |p| p.nnz());
        Self {
            sys: RefCell::new(sys),
            n,
            y0: y0.to_vec(),
            pattern,
            sparsity,
            map,
            vals: RefCell::new(vec![0.0; nvals]),
            ctx: FaerContext::default(),
            rhs_calls: Cell::new(0),
            jac_evals: Cell::new(0),
        }
    }

    /// The diffsol problem at `rtol` and scalar `atol` (initial step from diffsol's own
    /// estimate, started at 1).
    pub fn problem(self, rtol: f64, atol: f64) -> OdeSolverProblem<Self> {
        OdeBuilder::<M>::new()
            .rtol(rtol)
            .atol([atol])
            .build_from_eqn(self)
            .expect("valid problem")
    }

    /// Evaluates the analytic Jacobian at `(t, x)` into the value buffer.
    fn eval_jacobian(&self, t: f64, x: &[f64]) {
        self.jac_evals.set(self.jac_evals.get() + 1);
        let mut vals = self.vals.borrow_mut();
        let analytic = self
            .sys
            .borrow_mut()
            .jacobian(t, x, &mut vals)
            .expect("the Jacobian is defined along the solution");
        assert!(analytic, "the race's systems have analytic Jacobians");
    }
}

/// The right-hand side operator.
pub struct Rhs<'a, M: JacobianFill, S: OdeSystem + 'static>(&'a MsphEqn<M, S>);
/// The initial state.
pub struct Init<'a, M: JacobianFill, S: OdeSystem + 'static>(&'a MsphEqn<M, S>);

macro_rules! impl_op {
    ($t:ident) => {
        impl<M: JacobianFill, S: OdeSystem + 'static> Op for $t<'_, M, S> {
            type T = f64;
            type V = FaerVec<f64>;
            type M = M;
            type C = FaerContext;
            fn context(&self) -> &FaerContext {
                &self.0.ctx
            }
            fn nstates(&self) -> usize {
                self.0.n
            }
            fn nout(&self) -> usize {
                self.0.n
            }
            fn nparams(&self) -> usize {
                0
            }
        }
    };
}
impl_op!(Rhs);
impl_op!(Init);

impl<M: JacobianFill, S: OdeSystem + 'static> NonLinearOp for Rhs<'_, M, S> {
    fn call_inplace(&self, x: &FaerVec<f64>, t: f64, y: &mut FaerVec<f64>) {
        let e = self.0;
        e.rhs_calls.set(e.rhs_calls.get() + 1);
        y.for_each_batch_host([x], |y, [x], _| {
            e.sys
                .borrow_mut()
                .rhs(t, x, y)
                .expect("the right-hand side is defined along the solution")
        });
    }
}

impl<M: JacobianFill, S: OdeSystem + 'static> NonLinearOpJacobian for Rhs<'_, M, S> {
    fn jac_mul_inplace(&self, x: &FaerVec<f64>, t: f64, v: &FaerVec<f64>, y: &mut FaerVec<f64>) {
        let e = self.0;
        y.for_each_batch_host([x, v], |y, [x, v], _| {
            e.eval_jacobian(t, x);
            let vals = e.vals.borrow();
            match &e.pattern {
                None => {
                    for (i, yi) in y.iter_mut().enumerate().take(e.n) {
                        *yi = (0..e.n).map(|j| vals[i * e.n + j] * v[j]).sum();
                    }
                }
                Some(p) => {
                    for (i, yi) in y.iter_mut().enumerate().take(e.n) {
                        *yi = p
                            .row_range(i)
                            .zip(p.row(i))
                            .map(|(k, &j)| vals[k] * v[j])
                            .sum();
                    }
                }
            }
        });
    }
    fn jacobian_inplace(&self, x: &FaerVec<f64>, t: f64, y: &mut M) {
        let e = self.0;
        let xs = x.clone_as_vec();
        e.eval_jacobian(t, &xs[..e.n]);
        M::fill(y, e.n, &e.vals.borrow(), &e.map);
    }
    fn jacobian_sparsity(&self) -> Option<M::Sparsity> {
        self.0.sparsity.clone()
    }
}

impl<M: JacobianFill, S: OdeSystem + 'static> ConstantOp for Init<'_, M, S> {
    fn call_inplace(&self, _t: f64, y: &mut FaerVec<f64>) {
        y.for_each_batch_host([], |y, [], _| y.copy_from_slice(&self.0.y0));
    }
}

impl<M: JacobianFill, S: OdeSystem + 'static> Op for MsphEqn<M, S> {
    type T = f64;
    type V = FaerVec<f64>;
    type M = M;
    type C = FaerContext;
    fn context(&self) -> &FaerContext {
        &self.ctx
    }
    fn nstates(&self) -> usize {
        self.n
    }
    fn nout(&self) -> usize {
        self.n
    }
    fn nparams(&self) -> usize {
        0
    }
}

impl<'a, M: JacobianFill, S: OdeSystem + 'static> OdeEquationsRef<'a> for MsphEqn<M, S> {
    type Rhs = Rhs<'a, M, S>;
    type Mass = UnitCallable<M>;
    type Init = Init<'a, M, S>;
    type Out = UnitCallable<M>;
    type Root = UnitCallable<M>;
    type Reset = UnitCallable<M>;
}

impl<M: JacobianFill, S: OdeSystem + 'static> OdeEquations for MsphEqn<M, S> {
    fn rhs(&self) -> Rhs<'_, M, S> {
        Rhs(self)
    }
    fn mass(&self) -> Option<UnitCallable<M>> {
        None
    }
    fn init(&self) -> Init<'_, M, S> {
        Init(self)
    }
    fn set_params(&mut self, _p: &FaerVec<f64>) {}
    fn get_params(&self, _p: &mut FaerVec<f64>) {}
}
