//! The dense kernels of one backward-pass stage, written for the structure of the quadrotor
//! Jacobian: A is block upper triangular in the blocks (p, v, θ, ω, w) — p⁺ depends on
//! everything, v⁺ not on p, θ⁺ only on θ, ω, w, ω⁺ only on ω, w, w⁺ only on w — so column c of
//! A is zero below row `RMAX[c]` (checked by the Jacobian test). Matrices are column-major arrays of columns (nalgebra's storage); every
//! inner loop is an axpy over a contiguous column so the compiler vectorises it, and the
//! symmetric results (Q_xx, V_xx) are computed on their lower blocks and mirrored.
//!
//! Per stage (N_x = 16, N_u = 4):
//! W = V_xx A, Q_xx = ℓ_xx + Aᵀ W, Q_x = ℓ_x + Aᵀ V_x, VB = V_xx B, Q_u = ℓ_u + Bᵀ V_x,
//! Q_uu = ℓ_uu + Bᵀ VB, Q_uxᵀ = ℓ_uxᵀ + Aᵀ VB; and after the box QP,
//! V_xx' = Q_xx + Kᵀ (Q_uu K + Q_ux) + Q_uxᵀ K, V_x' = Q_x + Kᵀ (Q_uu k + Q_u) + Q_uxᵀ k.

// Index loops over fixed-size columns are what vectorises here.
#![allow(clippy::needless_range_loop)]

use nalgebra::{Matrix4, SMatrix, Vector4};

use crate::controller::model::{ErrorState, InputJacobian, StateJacobian, A_NONZERO_ROWS, NX};

/// Rows below which column c of A can be non-zero.
const RMAX: [usize; NX] = A_NONZERO_ROWS;

type Cols16 = [[f64; NX]; NX];

/// The quadratic expansion of the stage's Q function.
pub(crate) struct QExpansion {
    pub qxx: StateJacobian,
    pub qx: ErrorState,
    pub qu: Vector4<f64>,
    pub quu: Matrix4<f64>,
    pub qux: SMatrix<f64, 4, NX>,
    /// Q_uxᵀ, kept for the value update.
    pub quxt: SMatrix<f64, NX, 4>,
}

/// y += s x over the whole column.
#[inline(always)]
fn axpy(y: &mut [f64; NX], s: f64, x: &[f64; NX]) {
    for i in 0..NX {
        y[i] += s * x[i];
    }
}

/// y += s x on rows FROM.. (a constant, so the column stays in registers).
#[inline(always)]
fn axpy_from<const FROM: usize>(y: &mut [f64; NX], s: f64, x: &[f64; NX]) {
    for i in FROM..NX {
        y[i] += s * x[i];
    }
}

/// Columns 4b..4b+4 (FROM = 4b) of Q += Wᵀ A, rows FROM.. only.
#[inline(always)]
fn q_block<const FROM: usize>(q_c: &mut Cols16, a_c: &Cols16, wt: &Cols16) {
    for c in FROM..FROM + 4 {
        let mut col = q_c[c];
        for r in 0..RMAX[c] {
            axpy_from::<FROM>(&mut col, a_c[c][r], &wt[r]);
        }
        q_c[c] = col;
    }
}

/// Columns 4b..4b+4 (FROM = 4b) of V += Kᵀ M + Q_uxᵀ K, rows FROM.. only.
#[inline(always)]
fn v_block<const FROM: usize>(
    v_c: &mut Cols16,
    m: &SMatrix<f64, 4, NX>,
    gain: &SMatrix<f64, 4, NX>,
    kt_c: &[[f64; NX]; 4],
    qt_c: &[[f64; NX]; 4],
) {
    for c in FROM..FROM + 4 {
        let mut col = v_c[c];
        for j in 0..4 {
            axpy_from::<FROM>(&mut col, m[(j, c)], &kt_c[j]);
            axpy_from::<FROM>(&mut col, gain[(j, c)], &qt_c[j]);
        }
        v_c[c] = col;
    }
}

/// Mirror the lower triangle (from the block diagonal down) onto the upper.
#[inline(always)]
fn mirror_lower(m: &mut Cols16) {
    for c in 0..NX {
        for i in c + 1..NX {
            m[i][c] = m[c][i];
        }
    }
}

/// Q expansion from V' (vxx, vx), the stage Jacobians (a, b) and the cost derivatives.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub(crate) fn expand(
    a: &StateJacobian,
    b: &InputJacobian,
    lxx: &StateJacobian,
    lx: &ErrorState,
    lu: &Vector4<f64>,
    luu: &Matrix4<f64>,
    lux: &SMatrix<f64, 4, NX>,
    vxx: &StateJacobian,
    vx: &ErrorState,
) -> QExpansion {
    let a_c: &Cols16 = &a.data.0;
    let v_c: &Cols16 = &vxx.data.0;
    let b_c: &[[f64; NX]; 4] = &b.data.0;
    // W = V A (A's column c has rows < RMAX[c]), then Wᵀ so that rows of W are columns.
    let mut w = [[0.0; NX]; NX];
    for c in 0..NX {
        let mut col = [0.0; NX];
        for r in 0..RMAX[c] {
            axpy(&mut col, a_c[c][r], &v_c[r]);
        }
        w[c] = col;
    }
    let mut wt = [[0.0; NX]; NX];
    for c in 0..NX {
        for r in 0..NX {
            wt[r][c] = w[c][r];
        }
    }
    // Q_xx = ℓ_xx + Wᵀ A (= Aᵀ V A): column c = Σ_{r<RMAX[c]} A[r,c] W[r,:]ᵀ, lower blocks only.
    let mut qxx = *lxx;
    {
        let q_c: &mut Cols16 = &mut qxx.data.0;
        q_block::<0>(q_c, a_c, &wt);
        q_block::<4>(q_c, a_c, &wt);
        q_block::<8>(q_c, a_c, &wt);
        q_block::<12>(q_c, a_c, &wt);
        mirror_lower(q_c);
    }
    // Q_x = ℓ_x + Aᵀ V_x.
    let mut qx = *lx;
    for i in 0..NX {
        let mut s = 0.0;
        for r in 0..RMAX[i] {
            s += a_c[i][r] * vx[r];
        }
        qx[i] += s;
    }
    // VB = V B (B dense).
    let mut vb = [[0.0; NX]; 4];
    for j in 0..4 {
        let mut col = [0.0; NX];
        for r in 0..NX {
            axpy(&mut col, b_c[j][r], &v_c[r]);
        }
        vb[j] = col;
    }
    // Q_u = ℓ_u + Bᵀ V_x, Q_uu = ℓ_uu + Bᵀ V B.
    let mut qu = *lu;
    let mut quu = *luu;
    for j in 0..4 {
        let bj = &b_c[j];
        let mut s = 0.0;
        for r in 0..NX {
            s += bj[r] * vx[r];
        }
        qu[j] += s;
        for i in 0..4 {
            let mut s = 0.0;
            for r in 0..NX {
                s += bj[r] * vb[i][r];
            }
            quu[(j, i)] += s;
        }
    }
    // Q_ux = ℓ_ux + (VB)ᵀ A: column c = Σ_{r<RMAX[c]} A[r,c] (row r of VB).
    let mut qux = *lux;
    {
        let q_c: &mut [[f64; 4]; NX] = &mut qux.data.0;
        for c in 0..NX {
            for r in 0..RMAX[c] {
                let s = a_c[c][r];
                for j in 0..4 {
                    q_c[c][j] += s * vb[j][r];
                }
            }
        }
    }
    QExpansion {
        qxx,
        qx,
        qu,
        quu,
        quxt: qux.transpose(),
        qux,
    }
}

/// V_xx' = Q_xx + Kᵀ M + Q_uxᵀ K with M = Q_uu K + Q_ux (lower blocks, mirrored), and
/// V_x' = Q_x + Kᵀ (Q_uu k + Q_u) + Q_uxᵀ k. `kt` is Kᵀ (= `gain` transposed).
#[inline(always)]
pub(crate) fn value_update(
    e: &QExpansion,
    k: &Vector4<f64>,
    gain: &SMatrix<f64, 4, NX>,
    kt: &SMatrix<f64, NX, 4>,
    vxx: &mut StateJacobian,
    vx: &mut ErrorState,
) {
    let m = e.quu * gain + e.qux;
    let kt_c: &[[f64; NX]; 4] = &kt.data.0;
    let qt_c: &[[f64; NX]; 4] = &e.quxt.data.0;
    *vxx = e.qxx;
    {
        let v_c: &mut Cols16 = &mut vxx.data.0;
        v_block::<0>(v_c, &m, gain, kt_c, qt_c);
        v_block::<4>(v_c, &m, gain, kt_c, qt_c);
        v_block::<8>(v_c, &m, gain, kt_c, qt_c);
        v_block::<12>(v_c, &m, gain, kt_c, qt_c);
        mirror_lower(v_c);
    }
    let g = e.quu * k + e.qu;
    let mut out = e.qx;
    for j in 0..4 {
        for i in 0..NX {
            out[i] += kt_c[j][i] * g[j] + qt_c[j][i] * k[j];
        }
    }
    *vx = out;
}
