//! LQR on the linearised model: a continuous algebraic Riccati solver (matrix sign
//! function, refined by Newton–Kleinman), PBH stabilisability and detectability tests,
//! and the checks of the result.
//!
//! No crate has a trustworthy CARE solver (docs/decisions.md); this one is checked
//! against scipy's `solve_continuous_are` (tests/lqr.rs).

use nalgebra::{Complex, SMatrix, SVector, SymmetricEigen};

pub type M4 = SMatrix<f64, 4, 4>;
pub type V4 = SVector<f64, 4>;

#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum LqrError {
    #[error(
        "control.q = {q:?}: Q must be positive semi-definite (its smallest eigenvalue is {min_eig})"
    )]
    QNotPsd { q: Vec<f64>, min_eig: f64 },
    #[error("control.r = {0}: R must be positive and finite")]
    RNotPositive(f64),
    #[error(
        "(A, B) is not stabilisable: the mode with eigenvalue {re}{im:+}i cannot be reached by the force (for example vehicle.com_distance = 0 decouples θ from F)"
    )]
    NotStabilisable { re: f64, im: f64 },
    #[error(
        "(A, Q^1/2) is not detectable: the mode with eigenvalue {re}{im:+}i is not seen by Q (give it a positive weight in control.q)"
    )]
    NotDetectable { re: f64, im: f64 },
    #[error("the Riccati solver did not converge (relative residual {0:e})")]
    NoConvergence(f64),
}

/// The design and its checks.
#[derive(Debug, Clone, PartialEq)]
pub struct Lqr {
    /// F = −K·e.
    pub k: V4,
    pub p: M4,
    /// Eigenvalues of A − b·K, sorted by real part.
    pub poles: [Complex<f64>; 4],
    /// ‖AᵀP + PA − PbR⁻¹bᵀP + Q‖_F over the size of its terms.
    pub residual: f64,
}

fn sorted(mut ev: [Complex<f64>; 4]) -> [Complex<f64>; 4] {
    ev.sort_by(|x, y| x.re.total_cmp(&y.re).then(x.im.total_cmp(&y.im)));
    ev
}

/// Rank test: is `m`'s smallest singular value negligible against its largest?
fn rank_deficient<const R: usize, const C: usize>(m: &SMatrix<Complex<f64>, R, C>) -> bool
where
    nalgebra::Const<R>: nalgebra::DimMin<nalgebra::Const<C>>,
    nalgebra::DefaultAllocator: nalgebra::allocator::Allocator<<nalgebra::Const<R> as nalgebra::DimMin<nalgebra::Const<C>>>::Output>
        + nalgebra::allocator::Allocator<nalgebra::Const<R>, <nalgebra::Const<R> as nalgebra::DimMin<nalgebra::Const<C>>>::Output>
        + nalgebra::allocator::Allocator<<nalgebra::Const<R> as nalgebra::DimMin<nalgebra::Const<C>>>::Output, nalgebra::Const<C>>
        + nalgebra::allocator::Allocator<nalgebra::Const<C>>
        + nalgebra::allocator::Allocator<nalgebra::Const<R>>
        + nalgebra::allocator::Allocator<<<nalgebra::Const<R> as nalgebra::DimMin<nalgebra::Const<C>>>::Output as nalgebra::DimSub<nalgebra::U1>>::Output>,
    <nalgebra::Const<R> as nalgebra::DimMin<nalgebra::Const<C>>>::Output: nalgebra::DimSub<nalgebra::U1>,
{
    let sv = m.singular_values();
    let max = sv.iter().copied().fold(0.0, f64::max);
    let min = sv.iter().copied().fold(f64::INFINITY, f64::min);
    min <= 1e-10 * max.max(1e-300)
}

fn complexify<const R: usize, const C: usize>(
    m: &SMatrix<f64, R, C>,
) -> SMatrix<Complex<f64>, R, C> {
    m.map(|x| Complex::new(x, 0.0))
}

/// Eigenvalues of `a` with Re ≥ 0 (the modes that must be controllable and observable).
fn unstable_modes(a: &M4) -> Vec<Complex<f64>> {
    let ev: [Complex<f64>; 4] = a.complex_eigenvalues().into();
    ev.into_iter().filter(|z| z.re >= -1e-9).collect()
}

/// PBH: rank [A − λI, b] = 4 for every λ with Re λ ≥ 0.
pub fn check_stabilisable(a: &M4, b: &V4) -> Result<(), LqrError> {
    for lam in unstable_modes(a) {
        let mut m = SMatrix::<Complex<f64>, 4, 5>::zeros();
        m.fixed_view_mut::<4, 4>(0, 0)
            .copy_from(&(complexify(a) - M4::identity().map(|x| Complex::new(x, 0.0)) * lam));
        m.fixed_view_mut::<4, 1>(0, 4).copy_from(&complexify(b));
        if rank_deficient(&m.transpose()) {
            return Err(LqrError::NotStabilisable {
                re: lam.re,
                im: lam.im,
            });
        }
    }
    Ok(())
}

/// PBH: rank [A − λI; Q^½] = 4 for every λ with Re λ ≥ 0.
pub fn check_detectable(a: &M4, q_half: &M4) -> Result<(), LqrError> {
    for lam in unstable_modes(a) {
        let mut m = SMatrix::<Complex<f64>, 8, 4>::zeros();
        m.fixed_view_mut::<4, 4>(0, 0)
            .copy_from(&(complexify(a) - M4::identity().map(|x| Complex::new(x, 0.0)) * lam));
        m.fixed_view_mut::<4, 4>(4, 0)
            .copy_from(&complexify(q_half));
        if rank_deficient(&m) {
            return Err(LqrError::NotDetectable {
                re: lam.re,
                im: lam.im,
            });
        }
    }
    Ok(())
}

fn residual(a: &M4, b: &V4, q: &M4, r: f64, p: &M4) -> f64 {
    let pb = p * b;
    let quad = pb * pb.transpose() / r;
    let res = a.transpose() * p + p * a - quad + q;
    res.norm() / (q.norm() + 2.0 * (a.transpose() * p).norm() + quad.norm()).max(1e-300)
}

/// Solves (A − bK)ᵀX + X(A − bK) = −(Q + KᵀrK) for X by its 16×16 Kronecker form.
fn lyapunov(ac: &M4, rhs: &M4) -> Option<M4> {
    let mut big = SMatrix::<f64, 16, 16>::zeros();
    let act = ac.transpose();
    for i in 0..4 {
        for j in 0..4 {
            for k in 0..4 {
                // vec(AᵀX + XA) with column-major vec: (I ⊗ Aᵀ + Aᵀ ⊗ I)
                big[(i + 4 * j, k + 4 * j)] += act[(i, k)];
                big[(i + 4 * j, i + 4 * k)] += act[(j, k)];
            }
        }
    }
    let v = SVector::<f64, 16>::from_iterator(rhs.iter().copied());
    let x = big.lu().solve(&v)?;
    Some(M4::from_iterator(x.iter().copied()))
}

/// The stabilising solution of AᵀP + PA − P b r⁻¹ bᵀ P + Q = 0, and the gain.
pub fn design(a: &M4, b: &V4, q: &M4, r: f64) -> Result<Lqr, LqrError> {
    if !(r > 0.0 && r.is_finite()) {
        return Err(LqrError::RNotPositive(r));
    }
    let eig = SymmetricEigen::new(0.5 * (q + q.transpose()));
    let min_eig = eig.eigenvalues.min();
    if !q.iter().all(|v| v.is_finite())
        || min_eig.is_nan()
        || min_eig < -1e-12 * eig.eigenvalues.amax().max(1.0)
    {
        return Err(LqrError::QNotPsd {
            q: q.diagonal().iter().copied().collect(),
            min_eig,
        });
    }
    let q_half = eig.eigenvectors
        * M4::from_diagonal(&eig.eigenvalues.map(|l| l.max(0.0).sqrt()))
        * eig.eigenvectors.transpose();
    check_stabilisable(a, b)?;
    check_detectable(a, &q_half)?;

    // Matrix sign function of the Hamiltonian, with determinant scaling (Byers).
    let g = b * b.transpose() / r;
    let mut z = SMatrix::<f64, 8, 8>::zeros();
    z.fixed_view_mut::<4, 4>(0, 0).copy_from(a);
    z.fixed_view_mut::<4, 4>(0, 4).copy_from(&(-g));
    z.fixed_view_mut::<4, 4>(4, 0).copy_from(&(-q));
    z.fixed_view_mut::<4, 4>(4, 4).copy_from(&(-a.transpose()));
    for _ in 0..100 {
        let Some(inv) = z.try_inverse() else {
            return Err(LqrError::NoConvergence(f64::INFINITY));
        };
        let c = z.determinant().abs().powf(-1.0 / 8.0);
        let next = (z * c + inv / c) * 0.5;
        let done = (next - z).norm() <= 1e-12 * next.norm();
        z = next;
        if done {
            break;
        }
    }
    // The stable subspace is the null space of W + I, spanned by [I; P].
    let w = z;
    let id = M4::identity();
    let mut lhs = SMatrix::<f64, 8, 4>::zeros();
    lhs.fixed_view_mut::<4, 4>(0, 0)
        .copy_from(&w.fixed_view::<4, 4>(0, 4));
    lhs.fixed_view_mut::<4, 4>(4, 0)
        .copy_from(&(w.fixed_view::<4, 4>(4, 4) + id));
    let mut rhs = SMatrix::<f64, 8, 4>::zeros();
    rhs.fixed_view_mut::<4, 4>(0, 0)
        .copy_from(&(-(w.fixed_view::<4, 4>(0, 0) + id)));
    rhs.fixed_view_mut::<4, 4>(4, 0)
        .copy_from(&(-w.fixed_view::<4, 4>(4, 0)));
    let normal = lhs.transpose() * lhs;
    let mut p = normal
        .lu()
        .solve(&(lhs.transpose() * rhs))
        .ok_or(LqrError::NoConvergence(f64::INFINITY))?;
    p = 0.5 * (p + p.transpose());
    // Newton–Kleinman steps polish P to rounding level.
    for _ in 0..3 {
        let k = (b.transpose() * p) / r;
        let ac = a - b * k;
        let Some(next) = lyapunov(&ac, &(-(q + k.transpose() * k * r))) else {
            break;
        };
        let next = 0.5 * (next + next.transpose());
        if residual(a, b, q, r, &next) >= residual(a, b, q, r, &p) {
            break;
        }
        p = next;
    }
    let res = residual(a, b, q, r, &p);
    let k: V4 = (p * b) / r;
    let poles = sorted((a - b * k.transpose()).complex_eigenvalues().into());
    if res.is_nan() || res > 1e-9 || poles.iter().any(|z| z.re >= 0.0) {
        return Err(LqrError::NoConvergence(res));
    }
    Ok(Lqr {
        k,
        p,
        poles,
        residual: res,
    })
}
