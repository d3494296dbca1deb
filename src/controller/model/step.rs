//! One step of the accurate integrator (module docs of `controller::model`, "Discretisation")
//! and its exact Jacobians.

use super::*;

impl QuadModel {
    /// One step: x⁺ = f(x, u). `u` is used as given (the optimiser keeps it in the box).
    #[inline]
    pub fn step(&self, x: &QuadState, u: &Control) -> QuadState {
        let mut a = StateJacobian::zeros();
        let mut b = InputJacobian::zeros();
        match self.integrator {
            Integrator::Accurate => self.step_impl::<false>(x, u, &mut a, &mut b),
            Integrator::ExplicitEuler => self.step_euler::<false>(x, u, &mut a, &mut b),
        }
    }

    /// One step and its Jacobians A = ∂x⁺/∂δx, B = ∂x⁺/∂u in error-state coordinates (module
    /// docs). Every entry of `a` and `b` is overwritten.
    #[inline]
    pub fn step_with_jacobians(
        &self,
        x: &QuadState,
        u: &Control,
        a: &mut StateJacobian,
        b: &mut InputJacobian,
    ) -> QuadState {
        match self.integrator {
            Integrator::Accurate => self.step_impl::<true>(x, u, a, b),
            Integrator::ExplicitEuler => self.step_euler::<true>(x, u, a, b),
        }
    }

    /// Body angular acceleration I⁻¹(g − ω × (Iω + h) − C_ω ‖ω‖ ω) for node torque g and rotor
    /// momentum h, and (with `JAC`) its Jacobian in ω.
    #[inline(always)]
    pub(super) fn omega_dot<const JAC: bool>(&self, w: &Vec3, g: &Vec3, h: &Vec3) -> (Vec3, Mat3) {
        let iw = self.inertia_b * w;
        let n = w.norm();
        let drag = self.angular_drag_b.component_mul(w) * n;
        let f = self.inertia_inv_b * (g - w.cross(&(iw + h)) - drag);
        if !JAC {
            return (f, Mat3::zeros());
        }
        let mut dd = Mat3::zeros();
        if n > 1e-12 && self.angular_drag {
            let c = &self.angular_drag_b;
            dd = Mat3::from_diagonal(&(c * n)) + Mat3::from_diagonal(c) * (w * w.transpose()) / n;
        }
        let jac = self.inertia_inv_b * (so3::skew(&(iw + h)) - so3::skew(w) * self.inertia_b - dd);
        (f, jac)
    }

    #[inline(always)]
    pub(super) fn step_impl<const JAC: bool>(
        &self,
        x: &QuadState,
        u: &Control,
        a_out: &mut StateJacobian,
        b_out: &mut InputJacobian,
    ) -> QuadState {
        let h = self.dt_s;
        let w0 = &x.rotor_speed;
        // 1. Rotor speed nodes n_j = u + (w₀ − u) e_j and accelerations ṅ_j = −(w₀ − u) e_j / τ.
        let mut e = [Control::zeros(); 3];
        let mut inv_tau = Control::zeros();
        for i in 0..4 {
            let l = if u[i] > w0[i] {
                &self.lag_up[i]
            } else {
                &self.lag_down[i]
            };
            inv_tau[i] = l.inv_tau;
            for (ej, lj) in e.iter_mut().zip(l.e) {
                ej[i] = lj;
            }
        }
        let dw = w0 - u;
        let nodes: [Control; 3] = std::array::from_fn(|j| u + dw.component_mul(&e[j]));
        let sq: [Control; 3] = std::array::from_fn(|j| nodes[j].component_mul(&nodes[j]));
        let torque: [Vec3; 3] = std::array::from_fn(|j| {
            let ndot = -dw.component_mul(&e[j]).component_mul(&inv_tau);
            self.torque_per_sq * sq[j] - self.momentum_per_speed * ndot
        });
        let mom: [Vec3; 3] = std::array::from_fn(|j| self.momentum_per_speed * nodes[j]);

        // Stage input Jacobian [0₃ | ∂f/∂w₀ | ∂f/∂u] of ω̇ at node j and rates ω.
        let stage_input = |j: usize, w: &Vec3| -> Row3Rot {
            let mut s = Row3Rot::zeros();
            if JAC {
                let gyro = if self.rotor_inertia {
                    self.inertia_inv_b * so3::skew(w) * self.momentum_per_speed
                } else {
                    Matrix3x4::zeros()
                };
                for i in 0..4 {
                    let col = self.torque_inv.column(i) * (2.0 * nodes[j][i]) - gyro.column(i);
                    let react = self.momentum_inv.column(i) * (e[j][i] * inv_tau[i]);
                    s.set_column(3 + i, &(col * e[j][i] + react));
                    s.set_column(7 + i, &(col * (1.0 - e[j][i]) - react));
                }
            }
            s
        };

        // 2. RK4 on ω; D_* are the derivatives of the stage points with respect to [ω₀, w₀, u].
        let om0 = x.omega_b;
        let mut d0 = Row3Rot::zeros();
        if JAC {
            d0.fixed_columns_mut::<3>(0).copy_from(&Mat3::identity());
        }
        let (k1, f1) = self.omega_dot::<JAC>(&om0, &torque[0], &mom[0]);
        let omb = om0 + k1 * (0.5 * h);
        let (k2, f2) = self.omega_dot::<JAC>(&omb, &torque[1], &mom[1]);
        let omc = om0 + k2 * (0.5 * h);
        let (k3, f3) = self.omega_dot::<JAC>(&omc, &torque[1], &mom[1]);
        let omd = om0 + k3 * h;
        let (k4, f4) = self.omega_dot::<JAC>(&omd, &torque[2], &mom[2]);
        let om1 = om0 + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0);
        let phi = (om0 + (omb + omc) * 2.0 + omd) * (h / 6.0);
        let phi_half = phi * 0.5 - (om1 - om0) * (h / 8.0);

        let (mut d_om1, mut d_phi, mut d_phi_half) = (Row3Rot::zeros(), Row3Rot::zeros(), Row3Rot::zeros());
        if JAC {
            let dk1 = f1 * d0 + stage_input(0, &om0);
            let db = d0 + dk1 * (0.5 * h);
            let dk2 = f2 * db + stage_input(1, &omb);
            let dc = d0 + dk2 * (0.5 * h);
            let dk3 = f3 * dc + stage_input(1, &omc);
            let dd = d0 + dk3 * h;
            let dk4 = f4 * dd + stage_input(2, &omd);
            d_om1 = d0 + (dk1 + (dk2 + dk3) * 2.0 + dk4) * (h / 6.0);
            d_phi = (d0 + (db + dc) * 2.0 + dd) * (h / 6.0);
            d_phi_half = d_phi * 0.5 - (d_om1 - d0) * (h / 8.0);
        }

        // 3. Attitude.
        let q_step = so3::exp(&phi);
        let q_half = so3::exp(&phi_half);
        let r0 = so3::matrix(&x.q_wb);
        let e1 = so3::matrix(&q_step);
        let eh = so3::matrix(&q_half);
        let rh = r0 * eh;
        let r1 = r0 * e1;
        let q1 = Quat::new_normalize(*(x.q_wb * q_step).quaternion());

        // 4. Translation: Simpson on thrust + gravity, midpoint drag.
        let inv_m = 1.0 / self.mass_kg;
        let bacc: [Vec3; 3] = std::array::from_fn(|j| self.force_per_sq * sq[j] * inv_m);
        let g = self.gravity_w;
        let a0 = r0 * bacc[0] + g;
        let ah = rh * bacc[1] + g;
        let a1 = r1 * bacc[2] + g;
        let y = x.v_w + ah * (0.5 * h);
        let yb = rh.transpose() * y;
        let cyb = self.linear_drag_b.component_mul(&yb);
        let drag = -(rh * cyb) * inv_m;
        let v1 = x.v_w + (a0 + ah * 4.0 + a1) * (h / 6.0) + drag * h;
        let p1 = x.p_w + x.v_w * h + (a0 + ah * 2.0) * (h * h / 6.0) + drag * (0.5 * h * h);

        let w1 = nodes[2];
        if JAC {
            let jr1 = so3::right_jacobian(&phi);
            let jrh = so3::right_jacobian(&phi_half);
            // Attitude rows.
            let d_theta1 = jr1 * d_phi;
            // Rotation perturbations (in each node's body frame) of R₀, R½, R₁.
            let mut rho_h = Row3::zeros();
            rho_h.fixed_columns_mut::<3>(ITHETA).copy_from(&eh.transpose());
            rho_h.fixed_columns_mut::<11>(IOMEGA).copy_from(&(jrh * d_phi_half));
            // Acceleration derivatives.
            let node_speed_cols = |da: &mut Row3, r: &Mat3, j: usize| {
                let m = r * self.force_per_sq * inv_m;
                for i in 0..4 {
                    let col = m.column(i) * (2.0 * nodes[j][i]);
                    let mut c = da.column_mut(IROTOR + i);
                    c += col * e[j][i];
                    let mut c = da.column_mut(16 + i);
                    c += col * (1.0 - e[j][i]);
                }
            };
            let mut da0 = Row3::zeros();
            da0.fixed_columns_mut::<3>(ITHETA)
                .copy_from(&(-(r0 * so3::skew(&bacc[0]))));
            node_speed_cols(&mut da0, &r0, 0);
            let mut dah = -(rh * so3::skew(&bacc[1])) * rho_h;
            node_speed_cols(&mut dah, &rh, 1);
            let mut da1 = Row3::zeros();
            let s1 = -(r1 * so3::skew(&bacc[2]));
            da1.fixed_columns_mut::<3>(ITHETA).copy_from(&(s1 * e1.transpose()));
            da1.fixed_columns_mut::<11>(IOMEGA).copy_from(&(s1 * jr1 * d_phi));
            node_speed_cols(&mut da1, &r1, 2);
            // Drag: d = −(1/m) R½ C R½ᵀ y, y = v + h/2 a½.
            let mut dy = dah * (0.5 * h);
            dy.fixed_columns_mut::<3>(IV).add_assign(&Mat3::identity());
            let ddrag = match self.drag {
                DragKind::None => Row3::zeros(),
                // R C Rᵀ = c I: no attitude dependence.
                DragKind::Isotropic(c) => dy * (-c * inv_m),
                DragKind::General => {
                    let c = Mat3::from_diagonal(&self.linear_drag_b);
                    let d_dy = -(rh * c * rh.transpose()) * inv_m;
                    let d_drho = -(rh * (c * so3::skew(&yb) - so3::skew(&cyb))) * inv_m;
                    d_dy * dy + d_drho * rho_h
                }
            };

            let mut dv1 = (da0 + dah * 4.0 + da1) * (h / 6.0) + ddrag * h;
            dv1.fixed_columns_mut::<3>(IV).add_assign(&Mat3::identity());
            let mut dp1 = (da0 + dah * 2.0) * (h * h / 6.0) + ddrag * (0.5 * h * h);
            dp1.fixed_columns_mut::<3>(IP).add_assign(&Mat3::identity());
            dp1.fixed_columns_mut::<3>(IV).add_assign(&(Mat3::identity() * h));

            *a_out = StateJacobian::zeros();
            *b_out = InputJacobian::zeros();
            a_out
                .fixed_view_mut::<3, 16>(IP, 0)
                .copy_from(&dp1.fixed_columns::<16>(0));
            b_out
                .fixed_view_mut::<3, 4>(IP, 0)
                .copy_from(&dp1.fixed_columns::<4>(16));
            a_out
                .fixed_view_mut::<3, 16>(IV, 0)
                .copy_from(&dv1.fixed_columns::<16>(0));
            b_out
                .fixed_view_mut::<3, 4>(IV, 0)
                .copy_from(&dv1.fixed_columns::<4>(16));
            a_out.fixed_view_mut::<3, 3>(ITHETA, ITHETA).copy_from(&e1.transpose());
            a_out
                .fixed_view_mut::<3, 7>(ITHETA, IOMEGA)
                .copy_from(&d_theta1.fixed_columns::<7>(0));
            b_out
                .fixed_view_mut::<3, 4>(ITHETA, 0)
                .copy_from(&d_theta1.fixed_columns::<4>(7));
            a_out
                .fixed_view_mut::<3, 7>(IOMEGA, IOMEGA)
                .copy_from(&d_om1.fixed_columns::<7>(0));
            b_out
                .fixed_view_mut::<3, 4>(IOMEGA, 0)
                .copy_from(&d_om1.fixed_columns::<4>(7));
            for i in 0..4 {
                a_out[(IROTOR + i, IROTOR + i)] = e[2][i];
                b_out[(IROTOR + i, i)] = 1.0 - e[2][i];
            }
        }
        QuadState {
            p_w: p1,
            v_w: v1,
            q_wb: q1,
            omega_b: om1,
            rotor_speed: w1,
        }
    }
}
