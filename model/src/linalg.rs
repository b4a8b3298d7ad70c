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

pub(crate) fn cross3(a: Vec3, b: Vec3) -> Vec3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

pub(crate) fn norm3(a: Vec3) -> f64 {
    dot3(a, a).sqrt()
}

pub(crate) fn mat3_vec(m: &Mat3, v: Vec3) -> Vec3 {
    [dot3(m[0], v), dot3(m[1], v), dot3(m[2], v)]
}

/// `mᵀ·v`.
pub(crate) fn mat3_t_vec(m: &Mat3, v: Vec3) -> Vec3 {
    [
        m[0][0] * v[0] + m[1][0] * v[1] + m[2][0] * v[2],
        m[0][1] * v[0] + m[1][1] * v[1] + m[2][1] * v[2],
        m[0][2] * v[0] + m[1][2] * v[1] + m[2][2] * v[2],
    ]
}

pub(crate) fn zero6() -> Mat6 {
    [[0.0; 6]; 6]
}

pub(crate) fn mat6_vec(m: &Mat6, v: &[f64; 6]) -> [f64; 6] {
    let mut out = [0.0; 6];
    for (o, row) in out.iter_mut().zip(m.iter()) {
        *o = row.iter().zip(v.iter()).map(|(a, b)| a * b).sum();
    }
    out
}

/// `mᵀ·v`.
pub(crate) fn mat6_t_vec(m: &Mat6, v: &[f64; 6]) -> [f64; 6] {
    let mut out = [0.0; 6];
    for (row, &vi) in m.iter().zip(v.iter()) {
        for (o, &mij) in out.iter_mut().zip(row.iter()) {
            *o += mij * vi;
        }
    }
    out
}

pub(crate) fn dot6(a: &[f64; 6], b: &[f64; 6]) -> f64 {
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
    let scale = (0..6).map(|i| a[i][i].abs()).fold(0.0, f64::max);
    if !(scale.is_finite() && scale > 0.0) {
        return Err(SingularMatrix);
    }
    let threshold = 1e-13 * scale;
    // Below the diagonal: `l` holds L, `w` holds L·D (`w[i][j] = l[i][j]·d[j]`).
    let mut l = [[0.0; 6]; 6];
    let mut w = [[0.0; 6]; 6];
    let mut inverse_d = [0.0; 6];
    for j in 0..6 {
        let mut d = a[j][j];
        for k in 0..j {
            d -= w[j][k] * l[j][k];
        }
        if d.is_nan() || d <= threshold {
            return Err(SingularMatrix);
        }
        let inverse = 1.0 / d;
        inverse_d[j] = inverse;
        for i in (j + 1)..6 {
            let mut s = a[i][j];
            for k in 0..j {
                s -= l[i][k] * w[j][k];
            }
            w[i][j] = s;
            l[i][j] = s * inverse;
        }
    }
    // L·y = b, then Lᵀ·x = D⁻¹·y.
    let mut y = *b;
    for i in 1..6 {
        for k in 0..i {
            y[i] -= l[i][k] * y[k];
        }
    }
    let mut x = [0.0; 6];
    for i in (0..6).rev() {
        let mut s = y[i] * inverse_d[i];
        for k in (i + 1)..6 {
            s -= l[k][i] * x[k];
        }
        x[i] = s;
    }
    Ok(x)
}

/// Gaussian elimination with partial pivoting of `m` (to upper triangular, in place), applied
/// to `x` alongside; returns the reciprocals of the pivots (the diagonal of the result). Fails
/// when a pivot is below `1e-12` times the largest entry of `m` (numerically singular).
fn eliminate6(m: &mut Mat6, x: &mut [f64; 6]) -> Result<[f64; 6], SingularMatrix> {
    // Largest |entry| (NaN ignored, as f64::max would), as six independent column maxima
    // rather than one chain of 36 dependent f64::max calls.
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
    if !(scale.is_finite() && scale > 0.0) {
        return Err(SingularMatrix);
    }
    let threshold = 1e-12 * scale;
    let mut inverse_pivots = [0.0; 6];
    for col in 0..6 {
        let mut pivot_row = col;
        for row in (col + 1)..6 {
            if m[row][col].abs() > m[pivot_row][col].abs() {
                pivot_row = row;
            }
        }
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
/// times its largest entry), without solving anything.
pub fn lu_singular6(a: &Mat6) -> bool {
    let mut m = *a;
    eliminate6(&mut m, &mut [0.0; 6]).is_err()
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
}
