//! One step of the thesis's explicit Euler integrator ([`Integrator::ExplicitEuler`]) and its
//! Jacobians: the reference the accurate integrator is compared with.

use super::*;

impl QuadModel {
    /// [`Integrator::ExplicitEuler`].
    pub(super) fn step_euler<const JAC: bool>(
        &self,
        x: &QuadState,
        u: &Control,
        a_out: &mut StateJacobian,
        b_out: &mut InputJacobian,
    ) -> QuadState {
        let h = self.dt_s;
        let w0 = &x.rotor_speed;
        let mut e0 = Control::zeros();
        let mut e1 = Control::zeros();
        let mut inv_tau = Control::zeros();
        for i in 0..4 {
            let l = if u[i] > w0[i] {
                &self.lag_up[i]
            } else {
                &self.lag_down[i]
            };
            inv_tau[i] = l.inv_tau;
            e0[i] = l.e[0];
            e1[i] = l.e[2];
        }
        let dw = w0 - u;
        let n0 = u + dw.component_mul(&e0);
        let sq = n0.component_mul(&n0);
        let ndot = -dw.component_mul(&e0).component_mul(&inv_tau);
        let torque = self.torque_per_sq * sq - self.momentum_per_speed * ndot;
        let mom = self.momentum_per_speed * n0;
        let om0 = x.omega_b;
        let (k1, f1) = self.omega_dot::<JAC>(&om0, &torque, &mom);
        let om1 = om0 + k1 * h;
        // Normalised Euler quaternion step = rotation by 2 atan(h s / 2) about ω, s = ‖ω‖.
        let s = om0.norm();
        let (gs, dg) = if s < 1e-9 {
            (h, h)
        } else {
            (2.0 * (0.5 * h * s).atan() / s, h / (1.0 + (0.5 * h * s).powi(2)))
        };
        let phi = om0 * gs;
        let q_step = so3::exp(&phi);
        let q1 = Quat::new_normalize(*(x.q_wb * q_step).quaternion());
        let r0 = so3::matrix(&x.q_wb);
        let inv_m = 1.0 / self.mass_kg;
        let b0 = self.force_per_sq * sq * inv_m;
        let vb = r0.transpose() * x.v_w;
        let cvb = self.linear_drag_b.component_mul(&vb);
        let acc = r0 * b0 + self.gravity_w - (r0 * cvb) * inv_m;
        let v1 = x.v_w + acc * h;
        let p1 = x.p_w + x.v_w * h + acc * (0.5 * h * h);
        let w1 = u + dw.component_mul(&e1);
        if JAC {
            // Acceleration derivative wrt [δx, δu].
            let mut da = Row3::zeros();
            let c = Mat3::from_diagonal(&self.linear_drag_b);
            let d_rho = -(r0 * so3::skew(&b0)) - (r0 * (c * so3::skew(&vb) - so3::skew(&cvb))) * inv_m;
            da.fixed_columns_mut::<3>(ITHETA).copy_from(&d_rho);
            da.fixed_columns_mut::<3>(IV)
                .copy_from(&(-(r0 * c * r0.transpose()) * inv_m));
            let m = r0 * self.force_per_sq * inv_m;
            // ω̇ derivative wrt [δω, δw, δu].
            let gyro = self.inertia_inv_b * so3::skew(&om0) * self.momentum_per_speed;
            let mut dk = Row3Rot::zeros();
            dk.fixed_columns_mut::<3>(0).copy_from(&f1);
            for i in 0..4 {
                let col = m.column(i) * (2.0 * n0[i]);
                let mut cw = da.column_mut(IROTOR + i);
                cw += col * e0[i];
                let mut cu = da.column_mut(16 + i);
                cu += col * (1.0 - e0[i]);
                let tcol = self.torque_inv.column(i) * (2.0 * n0[i]) - gyro.column(i);
                let react = self.momentum_inv.column(i) * (e0[i] * inv_tau[i]);
                dk.set_column(3 + i, &(tcol * e0[i] + react));
                dk.set_column(7 + i, &(tcol * (1.0 - e0[i]) - react));
            }
            let om_hat = if s < 1e-9 { Vec3::zeros() } else { om0 / s };
            let oo = om_hat * om_hat.transpose();
            let dphi = (Mat3::identity() - oo) * gs + oo * dg;
            *a_out = StateJacobian::zeros();
            *b_out = InputJacobian::zeros();
            let mut dp = da * (0.5 * h * h);
            dp.fixed_columns_mut::<3>(IP).add_assign(&Mat3::identity());
            dp.fixed_columns_mut::<3>(IV).add_assign(&(Mat3::identity() * h));
            let mut dv = da * h;
            dv.fixed_columns_mut::<3>(IV).add_assign(&Mat3::identity());
            a_out
                .fixed_view_mut::<3, 16>(IP, 0)
                .copy_from(&dp.fixed_columns::<16>(0));
            b_out
                .fixed_view_mut::<3, 4>(IP, 0)
                .copy_from(&dp.fixed_columns::<4>(16));
            a_out
                .fixed_view_mut::<3, 16>(IV, 0)
                .copy_from(&dv.fixed_columns::<16>(0));
            b_out
                .fixed_view_mut::<3, 4>(IV, 0)
                .copy_from(&dv.fixed_columns::<4>(16));
            a_out
                .fixed_view_mut::<3, 3>(ITHETA, ITHETA)
                .copy_from(&so3::matrix(&q_step).transpose());
            a_out
                .fixed_view_mut::<3, 3>(ITHETA, IOMEGA)
                .copy_from(&(so3::right_jacobian(&phi) * dphi));
            let mut dom = dk * h;
            dom.fixed_columns_mut::<3>(0).add_assign(&Mat3::identity());
            a_out
                .fixed_view_mut::<3, 7>(IOMEGA, IOMEGA)
                .copy_from(&dom.fixed_columns::<7>(0));
            b_out
                .fixed_view_mut::<3, 4>(IOMEGA, 0)
                .copy_from(&dom.fixed_columns::<4>(7));
            for i in 0..4 {
                a_out[(IROTOR + i, IROTOR + i)] = e1[i];
                b_out[(IROTOR + i, i)] = 1.0 - e1[i];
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
