//! The allocation (mixer) matrix, derived from the rotor table's geometry — never hard-coded
//! (SPEC.md §3: the thesis's "+" equations on an "X" frame are the error this avoids).

use nalgebra::DMatrix;

use super::VehicleModel;

/// 6×n matrix A with [F_b; τ_b] = A · [ω₁², …, ωₙ²]: body force (N) and torque about the centre
/// of mass (N m) in FLU. Column i is kf_i [a_i; (r_i − c) × a_i − d_i m_i a_i].
#[derive(Debug, Clone, PartialEq)]
pub struct AllocationMatrix {
    /// The 6×n matrix: rows [F_x, F_y, F_z, τ_x, τ_y, τ_z] (N, N m, body FLU), one column per rotor
    /// in motor order, per unit of ω² ((rad/s)²).
    pub matrix: DMatrix<f64>,
}

impl AllocationMatrix {
    /// The allocation of `model`'s rotor table about its centre of mass.
    pub fn from_model(model: &VehicleModel) -> Self {
        let n = model.rotors.len();
        let mut m = DMatrix::zeros(6, n);
        for (i, r) in model.rotors.iter().enumerate() {
            let arm = r.position_b - model.com_b;
            let force = r.axis_b * r.motor_constant;
            let torque = arm.cross(&force) - r.axis_b * (r.spin.sign() * r.moment_constant * r.motor_constant);
            for k in 0..3 {
                m[(k, i)] = force[k];
                m[(3 + k, i)] = torque[k];
            }
        }
        AllocationMatrix { matrix: m }
    }

    /// Rows [Fz, τx, τy, τz]: the part a flat multirotor's mixer inverts.
    pub fn thrust_and_torques(&self) -> DMatrix<f64> {
        self.matrix.rows(2, 4).into_owned()
    }
}
