//! Fixed-size, stack-only linear algebra: 3-vectors, 3×3 and 6×6 matrices, a 6×6 Cholesky
//! factorisation (for the SPD mass matrix) and a 6×6 LU with partial pivoting (for the Jacobian).
//! Nothing here allocates, so a plant step allocates nothing.

/// A 3-vector.
pub type Vec3 = [f64; 3];
/// A 3×3 matrix, row-major.
pub type Mat3 = [[f64; 3]; 3];
/// A 6×6 matrix, row-major (`m[row][col]`).
pub type Mat6 = [[f64; 6]; 6];

pub(crate) fn add3(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

pub(crate) fn sub3(a: Vec3, b: Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub(crate) fn scale3(s: f64, a: Vec3) -> Vec3 {
    [s * a[0], s * a[1], s * a[2]]
}

pub(crate) fn dot3(a: Vec3, b: Vec3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// `a × b`.
pub fn cross3(a: Vec3, b: Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

pub(crate) fn norm3(a: Vec3) -> f64 {
    dot3(a, a).sqrt()
}

/// `m·v`.
pub fn mat3_vec(m: &Mat3, v: Vec3) -> Vec3 {
    [dot3(m[0], v), dot3(m[1], v), dot3(m[2], v)]
}

pub(crate) fn zero6() -> Mat6 {
    [[0.0; 6]; 6]
}

/// `m·v`.
#[inline]
pub fn mat6_vec(m: &Mat6, v: &[f64; 6]) -> [f64; 6] {
    let mut out = [0.0; 6];
    for (o, row) in out.iter_mut().zip(m.iter()) {
        *o = row.iter().zip(v.iter()).map(|(a, b)| a * b).sum();
    }
    out
}

/// `mᵀ·v`.
#[inline]
pub fn mat6_t_vec(m: &Mat6, v: &[f64; 6]) -> [f64; 6] {
    let mut out = [0.0; 6];
    for (row, &vi) in m.iter().zip(v.iter()) {
        for (o, &mij) in out.iter_mut().zip(row.iter()) {
            *o += mij * vi;
        }
    }
    out
}

/// `a·b`.
pub fn dot6(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    a.iter().zip(b.iter()).map(|(x, y)| x * y).sum()
}

/// The matrix is not positive definite (Cholesky) or is singular (LU).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SingularMatrix;

/// Solve `a·x = b` for a symmetric positive-definite `a` by the square-root-free Cholesky
/// factorisation `a = L·D·Lᵀ` (L unit lower triangular, D diagonal: D's entries are the squares
/// of the Cholesky pivots, so no square roots are taken). Reads only the lower triangle and
/// the diagonal of `a`. Fails when a pivot of D is not positive relative to the largest diagonal
/// entry of `a` (not positive definite).
pub fn cholesky_solve6(a: &Mat6, b: &[f64; 6]) -> Result<[f64; 6], SingularMatrix> {
    let mut factor = Ldlt6::ZERO;
    let [positive_definite] = Ldlt6::factor_n(|_, i, j| a[i][j], [&mut factor]);
    if !positive_definite {
        return Err(SingularMatrix);
    }
    Ok(factor.solve(b))
}

/// `a = L·D·Lᵀ` of a 6×6 symmetric positive-definite matrix, ready to solve with
/// ([`Ldlt6::solve`]): the part of [`cholesky_solve6`] that does not depend on the right-hand
/// side, so that it can be done ahead of time or for two matrices at once ([`Ldlt6::factor_n`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ldlt6 {
    /// L below the diagonal (the rest is unused).
    l: Mat6,
    /// `1/D`.
    inverse_d: [f64; 6],
}

impl Ldlt6 {
    /// A placeholder to factorise into.
    pub const ZERO: Ldlt6 = Ldlt6 {
        l: [[0.0; 6]; 6],
        inverse_d: [0.0; 6],
    };

    /// Factorises `N` matrices into `out`, the lower-triangle entry `(i, j)` (`i ≥ j`) of matrix
    /// `m` being `entry(m, i, j)` (callers that form a matrix as a sum, `M + Jᵀ·diag·J`, pass the
    /// sum instead of writing the matrix out; each entry is evaluated exactly once). Each
    /// matrix gets exactly the operations [`cholesky_solve6`] does; the `N` factorisations are
    /// interleaved column by column, so that their chains of dependent operations (a division
    /// per column) overlap. A matrix fails as in [`cholesky_solve6`] (a pivot of D not positive
    /// relative to its largest diagonal entry), without stopping the others; the result says
    /// which succeeded (its factor is then exactly [`cholesky_solve6`]'s).
    #[inline(always)]
    pub fn factor_n<const N: usize>(
        entry: impl Fn(usize, usize, usize) -> f64,
        out: [&mut Ldlt6; N],
    ) -> [bool; N] {
        let diagonal: [[f64; 6]; N] =
            std::array::from_fn(|m| std::array::from_fn(|i| entry(m, i, i)));
        let mut ok = [true; N];
        let mut threshold = [0.0; N];
        for m in 0..N {
            let scale = diagonal[m].iter().map(|d| d.abs()).fold(0.0, f64::max);
            ok[m] = scale.is_finite() && scale > 0.0;
            threshold[m] = 1e-13 * scale;
        }
        // Below the diagonal: `w` holds L·D (`w[i][j] = l[i][j]·d[j]`).
        let mut w = [[[0.0; 6]; 6]; N];
        for j in 0..6 {
            for m in 0..N {
                let (f, w) = (&mut *out[m], &mut w[m]);
                let mut d = diagonal[m][j];
                for k in 0..j {
                    d -= w[j][k] * f.l[j][k];
                }
                if d.is_nan() || d <= threshold[m] {
                    ok[m] = false;
                }
                let inverse = 1.0 / d;
                f.inverse_d[j] = inverse;
                for i in (j + 1)..6 {
                    let mut s = entry(m, i, j);
                    for k in 0..j {
                        s -= f.l[i][k] * w[j][k];
                    }
                    w[i][j] = s;
                    f.l[i][j] = s * inverse;
                }
            }
        }
        ok
    }

    /// `x` with `L·D·Lᵀ·x = b`: `L·y = b`, then `Lᵀ·x = D⁻¹·y`.
    #[inline(always)]
    pub fn solve(&self, b: &[f64; 6]) -> [f64; 6] {
        let l = &self.l;
        let mut y = *b;
        for i in 1..6 {
            for k in 0..i {
                y[i] -= l[i][k] * y[k];
            }
        }
        let mut x = [0.0; 6];
        for i in (0..6).rev() {
            let mut s = y[i] * self.inverse_d[i];
            for k in (i + 1)..6 {
                s -= l[k][i] * x[k];
            }
            x[i] = s;
        }
        x
    }
}

/// `1e-12` times the largest |entry| of `m` (NaN ignored, as f64::max would): the pivot
/// threshold of the LU functions, or `None` when that entry is zero or not finite. Six
/// independent column maxima rather than one chain of 36 dependent f64::max calls.
#[inline(always)]
fn pivot_threshold(m: &Mat6) -> Option<f64> {
    let mut column_max = [0.0_f64; 6];
    for row in m.iter() {
        for (c, v) in column_max.iter_mut().zip(row.iter()) {
            let magnitude = v.abs();
            if magnitude > *c {
                *c = magnitude;
            }
        }
    }
    let scale = column_max
        .iter()
        .fold(0.0_f64, |c, &v| if v > c { v } else { c });
    (scale.is_finite() && scale > 0.0).then_some(1e-12 * scale)
}

/// The row with the largest |entry| in column `col` at or below row `col` (the first such row).
#[inline(always)]
fn pivot_row(m: &Mat6, col: usize) -> usize {
    let mut pivot_row = col;
    for row in (col + 1)..6 {
        if m[row][col].abs() > m[pivot_row][col].abs() {
            pivot_row = row;
        }
    }
    pivot_row
}

/// Gaussian elimination with partial pivoting of `m` (to upper triangular, in place), applied
/// to `x` alongside; returns the reciprocals of the pivots (the diagonal of the result). Fails
/// when a pivot is below `1e-12` times the largest entry of `m` (numerically singular).
fn eliminate6(m: &mut Mat6, x: &mut [f64; 6]) -> Result<[f64; 6], SingularMatrix> {
    let threshold = pivot_threshold(m).ok_or(SingularMatrix)?;
    let mut inverse_pivots = [0.0; 6];
    for col in 0..6 {
        let pivot_row = pivot_row(m, col);
        let pivot = m[pivot_row][col];
        if pivot.is_nan() || pivot.abs() <= threshold {
            return Err(SingularMatrix);
        }
        m.swap(col, pivot_row);
        x.swap(col, pivot_row);
        let inverse_pivot = 1.0 / pivot;
        inverse_pivots[col] = inverse_pivot;
        for row in (col + 1)..6 {
            let f = m[row][col] * inverse_pivot;
            for k in (col + 1)..6 {
                m[row][k] -= f * m[col][k];
            }
            x[row] -= f * x[col];
        }
    }
    Ok(inverse_pivots)
}

/// Solve `a·x = b` by LU factorisation with partial pivoting. Fails when a pivot is below
/// `1e-12` times the largest entry of `a` (numerically singular).
pub fn lu_solve6(a: &Mat6, b: &[f64; 6]) -> Result<[f64; 6], SingularMatrix> {
    let mut m = *a;
    let mut x = *b;
    let inverse_pivots = eliminate6(&mut m, &mut x)?;
    for row in (0..6).rev() {
        let mut s = x[row];
        for k in (row + 1)..6 {
            s -= m[row][k] * x[k];
        }
        x[row] = s * inverse_pivots[row];
    }
    Ok(x)
}

/// Whether `a` is numerically singular by the test of [`lu_solve6`] (a pivot below `1e-12`
/// times its largest entry), without solving anything: the same elimination on `a` alone, so
/// the pivots, and with them the verdict, are those of [`lu_solve6`] bit for bit. It skips
/// what only a solve needs: the right-hand side and the last pivot's reciprocal.
pub fn lu_singular6(a: &Mat6) -> bool {
    let Some(threshold) = pivot_threshold(a) else {
        return true;
    };
    let mut m = *a;
    for col in 0..6 {
        let pivot_row = pivot_row(&m, col);
        let pivot = m[pivot_row][col];
        if pivot.is_nan() || pivot.abs() <= threshold {
            return true;
        }
        if col == 5 {
            break;
        }
        m.swap(col, pivot_row);
        let inverse_pivot = 1.0 / pivot;
        for row in (col + 1)..6 {
            let f = m[row][col] * inverse_pivot;
            for k in (col + 1)..6 {
                m[row][k] -= f * m[col][k];
            }
        }
    }
    false
}

/// Solve `aᵀ·x = b`.
pub fn lu_solve6_transposed(a: &Mat6, b: &[f64; 6]) -> Result<[f64; 6], SingularMatrix> {
    let mut t = zero6();
    for (i, row) in a.iter().enumerate() {
        for (j, &v) in row.iter().enumerate() {
            t[j][i] = v;
        }
    }
    lu_solve6(&t, b)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn test_matrix() -> Mat6 {
        let mut a = zero6();
        for (i, row) in a.iter_mut().enumerate() {
            for (j, v) in row.iter_mut().enumerate() {
                *v = 1.0 / (1.0 + i as f64 + j as f64) + if i == j { 2.0 } else { 0.0 };
            }
        }
        a
    }

    #[test]
    fn cholesky_and_lu_solve_a_known_system() {
        let a = test_matrix();
        let x_true = [1.0, -2.0, 0.5, 3.0, -1.5, 0.25];
        let b = mat6_vec(&a, &x_true);
        for x in [cholesky_solve6(&a, &b).unwrap(), lu_solve6(&a, &b).unwrap()] {
            for (xi, ti) in x.iter().zip(x_true.iter()) {
                assert!((xi - ti).abs() < 1e-12, "{xi} vs {ti}");
            }
        }
        let bt = mat6_t_vec(&a, &x_true);
        let xt = lu_solve6_transposed(&a, &bt).unwrap();
        for (xi, ti) in xt.iter().zip(x_true.iter()) {
            assert!((xi - ti).abs() < 1e-12);
        }
    }

    #[test]
    fn singular_and_indefinite_matrices_are_rejected() {
        let mut a = test_matrix();
        a[3] = a[2];
        assert_eq!(lu_solve6(&a, &[1.0; 6]), Err(SingularMatrix));
        assert!(lu_singular6(&a));
        assert!(!lu_singular6(&test_matrix()));
        let mut indefinite = test_matrix();
        indefinite[4][4] = -1.0;
        assert_eq!(cholesky_solve6(&indefinite, &[1.0; 6]), Err(SingularMatrix));
    }
    /// A deterministic stream of numbers in [−1, 1).
    struct Stream(u64);

    impl Stream {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            (self.0 >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        }

        fn matrix(&mut self) -> Mat6 {
            let mut m = zero6();
            for v in m.iter_mut().flatten() {
                *v = self.next();
            }
            m
        }
    }

    /// `lu_singular6` skips the right-hand side and the last reciprocal of the elimination
    /// `lu_solve6` does; its verdict must be `lu_solve6`'s on every matrix, in particular at
    /// the pivot threshold: rank-deficient matrices moved off singularity by 1e-16…1e-8 of
    /// their scale (either side of the 1e-12 threshold), and NaN, infinite and zero entries.
    #[test]
    fn the_singularity_test_gives_the_verdict_of_the_solve() {
        let mut stream = Stream(7);
        let (mut singular, mut regular) = (0, 0);
        for case in 0..20_000 {
            let mut a = stream.matrix();
            if case % 2 == 1 {
                // Row 5 a combination of two others, then nudged.
                let (p, q) = (case % 5, (case / 5) % 5);
                let (s, t) = (stream.next(), stream.next());
                let nudge = 10f64.powf(-16.0 + 8.0 * (stream.next() + 1.0) / 2.0);
                for k in 0..6 {
                    a[5][k] = s * a[p][k] + t * a[q][k] + nudge * stream.next();
                }
            }
            if case % 997 == 0 {
                a[case % 6][(case / 6) % 6] = [f64::NAN, f64::INFINITY, 0.0][case % 3];
            }
            let verdict = lu_singular6(&a);
            assert_eq!(
                verdict,
                lu_solve6(&a, &[1.0; 6]).is_err(),
                "case {case}: {a:?}"
            );
            if verdict {
                singular += 1;
            } else {
                regular += 1;
            }
        }
        assert!(
            singular > 1000 && regular > 1000,
            "{singular} singular, {regular} regular"
        );
        assert!(lu_singular6(&zero6()));
    }

    /// Two factorisations interleaved give each matrix exactly what `cholesky_solve6` gives it
    /// alone (bit for bit), also when the other one fails.
    #[test]
    fn paired_factorisations_solve_as_single_ones() {
        let mut stream = Stream(11);
        let mut failures = 0;
        for case in 0..5_000 {
            let matrices: [Mat6; 2] = std::array::from_fn(|_| {
                let b = stream.matrix();
                let mut a = zero6();
                for i in 0..6 {
                    for j in 0..6 {
                        a[i][j] = (0..6).map(|k| b[k][i] * b[k][j]).sum::<f64>();
                    }
                    a[i][i] += 1e-3;
                }
                a
            });
            let mut matrices = matrices;
            if case % 3 == 0 {
                matrices[case % 2][2][2] = -1.0;
            }
            let rhs = [stream.next(), 1.0, -2.0, stream.next(), 0.5, 3.0];
            let (mut first, mut second) = (Ldlt6::ZERO, Ldlt6::ZERO);
            let ok = Ldlt6::factor_n(|m, i, j| matrices[m][i][j], [&mut first, &mut second]);
            for (m, (factor, ok)) in [first, second].iter().zip(ok).enumerate() {
                let alone = cholesky_solve6(&matrices[m], &rhs);
                match alone {
                    Ok(x) => {
                        assert!(ok, "case {case}, matrix {m}");
                        let paired = factor.solve(&rhs);
                        assert_eq!(paired.map(f64::to_bits), x.map(f64::to_bits), "case {case}");
                    }
                    Err(_) => {
                        assert!(!ok, "case {case}, matrix {m}");
                        failures += 1;
                    }
                }
            }
        }
        assert!(failures > 1000, "{failures}");
    }
}
