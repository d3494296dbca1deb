//! The box-constrained quadratic program of the control-limited DDP backward pass,
//!
//!   min_δu ½ δuᵀ H δu + gᵀ δu   subject to   lower ≤ δu ≤ upper,
//!
//! solved by projected Newton (Tassa, Mansard & Todorov 2014, "Control-limited differential
//! dynamic programming", ICRA, Algorithm 3; their `boxQP.m`): at each iterate, the dimensions at
//! a bound whose gradient pushes outwards are *clamped*; a Newton step is taken on the *free*
//! ones (Cholesky of H restricted to them) and projected back into the box with an Armijo
//! backtracking search. Four controls, so everything is a static 4×4.

// Index loops read as the textbook formulas here.
#![allow(clippy::needless_range_loop)]

use nalgebra::{Matrix4, Vector4};

const MAX_ITERATIONS: usize = 100;
const MIN_GRADIENT: f64 = 1e-8;
const MIN_RELATIVE_IMPROVEMENT: f64 = 1e-8;
const STEP_DECREASE: f64 = 0.6;
const MIN_STEP: f64 = 1e-22;
const ARMIJO: f64 = 0.1;

/// The solution: δu, which dimensions are free (not held at a bound), and the Cholesky factor
/// of H̃ — H with the clamped rows and columns replaced by the identity — so that
/// `solve_free` applies H_ff⁻¹ on the free dimensions and gives 0 on the clamped ones.
pub(crate) struct BoxQp {
    pub x: Vector4<f64>,
    pub free: [bool; 4],
    chol: Chol4,
}

/// Cholesky factor L (lower, row-major) of a 4×4 symmetric positive-definite matrix, with the
/// reciprocals of its diagonal.
#[derive(Debug, Clone, Copy)]
struct Chol4 {
    l: [[f64; 4]; 4],
    inv_diag: [f64; 4],
}

impl Chol4 {
    /// None unless every pivot is positive (NaN included).
    #[inline]
    fn new(m: &Matrix4<f64>) -> Option<Self> {
        let mut l = [[0.0; 4]; 4];
        let mut inv_diag = [0.0; 4];
        for j in 0..4 {
            let mut d = m[(j, j)];
            for k in 0..j {
                d -= l[j][k] * l[j][k];
            }
            if d.is_nan() || d <= 0.0 {
                return None;
            }
            let dj = d.sqrt();
            l[j][j] = dj;
            inv_diag[j] = 1.0 / dj;
            for i in j + 1..4 {
                let mut s = m[(i, j)];
                for k in 0..j {
                    s -= l[i][k] * l[j][k];
                }
                l[i][j] = s * inv_diag[j];
            }
        }
        Some(Chol4 { l, inv_diag })
    }

    /// b ← (L Lᵀ)⁻¹ b.
    #[inline]
    fn solve(&self, b: &mut [f64; 4]) {
        let l = &self.l;
        for i in 0..4 {
            let mut s = b[i];
            for k in 0..i {
                s -= l[i][k] * b[k];
            }
            b[i] = s * self.inv_diag[i];
        }
        for i in (0..4).rev() {
            let mut s = b[i];
            for k in i + 1..4 {
                s -= l[k][i] * b[k];
            }
            b[i] = s * self.inv_diag[i];
        }
    }
}

/// H restricted to the free set is not positive definite.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct NotPositiveDefinite;

impl BoxQp {
    /// H_ff⁻¹ R_f on the free rows of each column of the 4×C matrix R, 0 on the clamped rows
    /// (in place). R is given by its four rows, so the substitutions run over all C columns at
    /// once as row axpys (every entry sees the same operations as a column-by-column solve).
    // Inlined so that it is compiled with the caller's target features (the AVX2 backward pass).
    #[inline(always)]
    pub fn solve_free_rows<const C: usize>(&self, rows: &mut [[f64; C]; 4]) {
        for (row, free) in rows.iter_mut().zip(self.free) {
            if !free {
                *row = [0.0; C];
            }
        }
        let l = &self.chol.l;
        let d = &self.chol.inv_diag;
        for i in 0..4 {
            let mut s = rows[i];
            for k in 0..i {
                sub_scaled(&mut s, l[i][k], &rows[k]);
            }
            rows[i] = s.map(|x| x * d[i]);
        }
        for i in (0..4).rev() {
            let mut s = rows[i];
            for k in i + 1..4 {
                sub_scaled(&mut s, l[k][i], &rows[k]);
            }
            rows[i] = s.map(|x| x * d[i]);
        }
    }
}

/// y −= a x, entry by entry.
#[inline(always)]
fn sub_scaled<const C: usize>(y: &mut [f64; C], a: f64, x: &[f64; C]) {
    for (y, x) in y.iter_mut().zip(x) {
        *y -= a * x;
    }
}

fn masked(h: &Matrix4<f64>, free: &[bool; 4]) -> Matrix4<f64> {
    let mut m = *h;
    for i in 0..4 {
        if !free[i] {
            m.row_mut(i).fill(0.0);
            m.column_mut(i).fill(0.0);
            m[(i, i)] = 1.0;
        }
    }
    m
}

fn clamp(x: &Vector4<f64>, lo: &Vector4<f64>, hi: &Vector4<f64>) -> Vector4<f64> {
    Vector4::from_fn(|i, _| x[i].clamp(lo[i], hi[i]))
}

fn value(h: &Matrix4<f64>, g: &Vector4<f64>, x: &Vector4<f64>) -> f64 {
    x.dot(g) + 0.5 * x.dot(&(h * x))
}

fn clamped_set(x: &Vector4<f64>, grad: &Vector4<f64>, lo: &Vector4<f64>, hi: &Vector4<f64>) -> [bool; 4] {
    std::array::from_fn(|i| !((x[i] <= lo[i] && grad[i] > 0.0) || (x[i] >= hi[i] && grad[i] < 0.0)))
}

/// Solve the QP from the warm start `x0` (projected into the box first). `lower ≤ upper` is the
/// caller's responsibility.
pub(crate) fn solve(
    h: &Matrix4<f64>,
    g: &Vector4<f64>,
    lower: &Vector4<f64>,
    upper: &Vector4<f64>,
    x0: &Vector4<f64>,
) -> Result<BoxQp, NotPositiveDefinite> {
    let mut x = clamp(x0, lower, upper);
    let mut val = value(h, g, &x);
    let mut free = [true; 4];
    let mut chol: Option<Chol4> = None;
    for iter in 0..MAX_ITERATIONS {
        let grad = g + h * x;
        let new_free = clamped_set(&x, &grad, lower, upper);
        if new_free.iter().all(|f| !f) {
            free = new_free;
            break;
        }
        if chol.is_none() || new_free != free {
            free = new_free;
            chol = Some(Chol4::new(&masked(h, &free)).ok_or(NotPositiveDefinite)?);
        }
        let Some(c) = chol.as_ref() else { break };
        let gnorm: f64 = (0..4)
            .filter(|&i| free[i])
            .map(|i| grad[i] * grad[i])
            .sum::<f64>()
            .sqrt();
        if gnorm < MIN_GRADIENT {
            break;
        }
        // Newton step on the free dimensions with the clamped ones held: H_ff x_f = −(g + H x_c)_f.
        let x_clamped = Vector4::from_fn(|i, _| if free[i] { 0.0 } else { x[i] });
        let mut rhs = -(g + h * x_clamped);
        for i in 0..4 {
            if !free[i] {
                rhs[i] = 0.0;
            }
        }
        c.solve(&mut rhs.data.0[0]);
        let search = Vector4::from_fn(|i, _| if free[i] { rhs[i] - x[i] } else { 0.0 });
        let sdotg = search.dot(&grad);
        if sdotg >= 0.0 {
            break;
        }
        let mut step = 1.0;
        let mut xc = clamp(&(x + search * step), lower, upper);
        let mut vc = value(h, g, &xc);
        let mut failed = false;
        while (vc - val) / (step * sdotg) < ARMIJO {
            step *= STEP_DECREASE;
            if step < MIN_STEP {
                failed = true;
                break;
            }
            xc = clamp(&(x + search * step), lower, upper);
            vc = value(h, g, &xc);
        }
        if failed {
            break;
        }
        let improvement = val - vc;
        x = xc;
        val = vc;
        if iter > 0 && improvement < MIN_RELATIVE_IMPROVEMENT * val.abs() {
            break;
        }
    }
    // The free set and factor at the final point (used for the feedback gains).
    let grad = g + h * x;
    let final_free = clamped_set(&x, &grad, lower, upper);
    let chol = match chol {
        Some(c) if final_free == free => c,
        _ => Chol4::new(&masked(h, &final_free)).ok_or(NotPositiveDefinite)?,
    };
    Ok(BoxQp {
        x,
        free: final_free,
        chol,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interior_minimum_is_the_newton_step() {
        let h = Matrix4::from_diagonal(&Vector4::new(1.0, 2.0, 3.0, 4.0));
        let g = Vector4::new(-1.0, -2.0, 3.0, 0.0);
        let r = solve(
            &h,
            &g,
            &Vector4::repeat(-10.0),
            &Vector4::repeat(10.0),
            &Vector4::zeros(),
        )
        .unwrap();
        assert!((r.x - Vector4::new(1.0, 1.0, -1.0, 0.0)).norm() < 1e-12);
        assert!(r.free.iter().all(|f| *f));
    }

    #[test]
    fn bound_is_active_and_clamped_dimension_gets_no_gain() {
        // Coupled H; unconstrained optimum x = (2, ...) is outside x₀ ≤ 1.
        let mut h = Matrix4::identity() * 2.0;
        h[(0, 1)] = 0.5;
        h[(1, 0)] = 0.5;
        let g = Vector4::new(-4.0, 0.0, 0.0, 0.0);
        let r = solve(&h, &g, &Vector4::repeat(-1.0), &Vector4::repeat(1.0), &Vector4::zeros()).unwrap();
        assert!((r.x[0] - 1.0).abs() < 1e-12);
        // KKT on the free dims: (g + H x)_1 = 0.5·1 + 2 x₁ = 0.
        assert!((r.x[1] + 0.25).abs() < 1e-9, "{}", r.x);
        assert!(!r.free[0] && r.free[1]);
        let mut rows = [[1.0; 2]; 4];
        r.solve_free_rows(&mut rows);
        assert_eq!(rows[0], [0.0, 0.0]);
        // The free rows solve H_ff y = 1 (clamped row 0 dropped): y = 1/2.
        assert!(rows[1..].iter().flatten().all(|y| (y - 0.5).abs() < 1e-12), "{rows:?}");
    }

    #[test]
    fn indefinite_hessian_is_reported() {
        let h = Matrix4::from_diagonal(&Vector4::new(1.0, -1.0, 1.0, 1.0));
        let g = Vector4::new(0.1, 0.1, 0.1, 0.1);
        assert!(solve(&h, &g, &Vector4::repeat(-1.0), &Vector4::repeat(1.0), &Vector4::zeros()).is_err());
    }
}
