//! Building the controller model from a vehicle model (or the thesis's parameters), and its
//! accessors.

use super::*;

fn check(name: &'static str, value: f64, ok: bool, why: &'static str) -> Result<(), ControllerModelError> {
    if value.is_finite() && ok {
        Ok(())
    } else {
        Err(ControllerModelError::BadParameter { name, value, why })
    }
}

impl QuadModel {
    /// The model of `vehicle` (exactly 4 rotors) under gravity `gravity` (m/s², along −z world)
    /// for steps of `dt_s` seconds. Effects follow the vehicle's switches: motor lag, rotor
    /// gyroscopic terms, body drag and angular damping.
    pub fn from_vehicle(vehicle: &VehicleModel, gravity: f64, dt_s: f64) -> Result<Self, ControllerModelError> {
        if vehicle.rotors.len() != 4 {
            return Err(ControllerModelError::RotorCount {
                vehicle: vehicle.name.clone(),
                rotors: vehicle.rotors.len(),
            });
        }
        check("dt_s", dt_s, dt_s > 0.0, "must be positive")?;
        check("gravity", gravity, true, "must be finite")?;
        check("mass_kg", vehicle.mass_kg, vehicle.mass_kg > 0.0, "must be positive")?;
        let inertia_inv_b = vehicle
            .inertia_b
            .try_inverse()
            .ok_or_else(|| ControllerModelError::SingularInertia(vehicle.name.clone()))?;
        let fx = &vehicle.effects;
        let mut force_per_sq = Matrix3x4::zeros();
        let mut torque_per_sq = Matrix3x4::zeros();
        let mut momentum_per_speed = Matrix3x4::zeros();
        let mut max_speed = Control::zeros();
        let mut lag_up = [LagConsts::new(0.0, dt_s, false); 4];
        let mut lag_down = lag_up;
        for (i, r) in vehicle.rotors.iter().enumerate() {
            check(
                "motor_constant",
                r.motor_constant,
                r.motor_constant > 0.0,
                "must be positive",
            )?;
            check("moment_constant", r.moment_constant, true, "must be finite")?;
            check(
                "max_speed_rad_s",
                r.max_speed_rad_s,
                r.max_speed_rad_s > 0.0,
                "must be positive",
            )?;
            check(
                "time_constant_up_s",
                r.time_constant_up_s,
                r.time_constant_up_s >= 0.0,
                "must be ≥ 0",
            )?;
            check(
                "time_constant_down_s",
                r.time_constant_down_s,
                r.time_constant_down_s >= 0.0,
                "must be ≥ 0",
            )?;
            let arm = r.position_b - vehicle.com_b;
            let force = r.axis_b * r.motor_constant;
            let torque = arm.cross(&force) - r.axis_b * (r.spin.sign() * r.moment_constant * r.motor_constant);
            force_per_sq.set_column(i, &force);
            torque_per_sq.set_column(i, &torque);
            if fx.rotor_gyroscopic {
                momentum_per_speed.set_column(i, &(r.axis_b * (r.inertia_kg_m2 * r.spin.sign())));
            }
            max_speed[i] = r.max_speed_rad_s;
            lag_up[i] = LagConsts::new(r.time_constant_up_s, dt_s, fx.motor_lag);
            lag_down[i] = LagConsts::new(r.time_constant_down_s, dt_s, fx.motor_lag);
        }
        let aero = &vehicle.aero;
        let linear_drag_b = if fx.body_drag {
            aero.linear_drag_b
        } else {
            Vec3::zeros()
        };
        let angular_drag_b = if fx.angular_drag {
            aero.angular_drag_b
        } else {
            Vec3::zeros()
        };
        Self::assemble(AssembleArgs {
            dt_s,
            mass_kg: vehicle.mass_kg,
            inertia_b: vehicle.inertia_b,
            inertia_inv_b,
            gravity,
            force_per_sq,
            torque_per_sq,
            momentum_per_speed,
            linear_drag_b,
            angular_drag_b,
            max_speed,
            lag_up,
            lag_down,
            layout: TorqueLayout::Geometry,
        })
    }

    /// The thesis's own model (thesis eqs. 1.20–1.31): thrust kf w² along body z, torques
    /// τ = [l kf (w₂² − w₄²), l kf (w₃² − w₁²), km (w₁² − w₂² + w₃² − w₄²)] (rotors numbered 1–4
    /// as the thesis does = motor order 0–3 here), no drag, no lag, no rotor inertia.
    pub fn thesis_plus(params: &ThesisParams, dt_s: f64) -> Result<Self, ControllerModelError> {
        let p = params;
        check("dt_s", dt_s, dt_s > 0.0, "must be positive")?;
        check("mass_kg", p.mass_kg, p.mass_kg > 0.0, "must be positive")?;
        check("kf", p.kf, p.kf > 0.0, "must be positive")?;
        check("km", p.km, true, "must be finite")?;
        check("arm_m", p.arm_m, p.arm_m > 0.0, "must be positive")?;
        check(
            "max_speed_rad_s",
            p.max_speed_rad_s,
            p.max_speed_rad_s > 0.0,
            "must be positive",
        )?;
        check("gravity", p.gravity, true, "must be finite")?;
        for k in 0..3 {
            check(
                "inertia_diag",
                p.inertia_diag[k],
                p.inertia_diag[k] > 0.0,
                "must be positive",
            )?;
        }
        let inertia_b = Mat3::from_diagonal(&p.inertia_diag);
        let inertia_inv_b = Mat3::from_diagonal(&p.inertia_diag.map(|x| 1.0 / x));
        let lk = p.arm_m * p.kf;
        #[rustfmt::skip]
        let torque_per_sq = Matrix3x4::new(
            0.0, lk, 0.0, -lk,
            -lk, 0.0, lk, 0.0,
            p.km, -p.km, p.km, -p.km,
        );
        let mut force_per_sq = Matrix3x4::zeros();
        force_per_sq.row_mut(2).fill(p.kf);
        let none = [LagConsts::new(0.0, dt_s, false); 4];
        Self::assemble(AssembleArgs {
            dt_s,
            mass_kg: p.mass_kg,
            inertia_b,
            inertia_inv_b,
            gravity: p.gravity,
            force_per_sq,
            torque_per_sq,
            momentum_per_speed: Matrix3x4::zeros(),
            linear_drag_b: Vec3::zeros(),
            angular_drag_b: Vec3::zeros(),
            max_speed: Control::repeat(p.max_speed_rad_s),
            lag_up: none,
            lag_down: none,
            layout: TorqueLayout::ThesisPlus,
        })
    }

    fn assemble(a: AssembleArgs) -> Result<Self, ControllerModelError> {
        let vertical: f64 = a.force_per_sq.row(2).sum();
        let weight = a.mass_kg * a.gravity;
        check(
            "vertical thrust per ω²",
            vertical,
            vertical > 0.0,
            "rotors must push up",
        )?;
        Ok(QuadModel {
            dt_s: a.dt_s,
            mass_kg: a.mass_kg,
            inertia_b: a.inertia_b,
            inertia_inv_b: a.inertia_inv_b,
            gravity_w: Vec3::new(0.0, 0.0, -a.gravity),
            force_per_sq: a.force_per_sq,
            torque_per_sq: a.torque_per_sq,
            momentum_per_speed: a.momentum_per_speed,
            momentum_inv: a.inertia_inv_b * a.momentum_per_speed,
            torque_inv: a.inertia_inv_b * a.torque_per_sq,
            linear_drag_b: a.linear_drag_b,
            angular_drag_b: a.angular_drag_b,
            max_speed: a.max_speed,
            lag_up: a.lag_up,
            lag_down: a.lag_down,
            layout: a.layout,
            integrator: Integrator::Accurate,
            drag: match a.linear_drag_b {
                c if c == Vec3::zeros() => DragKind::None,
                c if c.x == c.y && c.y == c.z => DragKind::Isotropic(c.x),
                _ => DragKind::General,
            },
            rotor_inertia: a.momentum_per_speed != Matrix3x4::zeros(),
            angular_drag: a.angular_drag_b != Vec3::zeros(),
            hover_speed: (weight.max(0.0) / vertical).sqrt(),
        })
    }

    /// The same model for another step length.
    pub fn with_dt(&self, dt_s: f64) -> Result<Self, ControllerModelError> {
        check("dt_s", dt_s, dt_s > 0.0, "must be positive")?;
        let mut m = self.clone();
        let relag = |l: &LagConsts| LagConsts::new(if l.inv_tau > 0.0 { 1.0 / l.inv_tau } else { 0.0 }, dt_s, true);
        m.lag_up = self.lag_up.map(|l| relag(&l));
        m.lag_down = self.lag_down.map(|l| relag(&l));
        m.dt_s = dt_s;
        Ok(m)
    }

    /// The same model with another integrator.
    pub fn with_integrator(mut self, integrator: Integrator) -> Self {
        self.integrator = integrator;
        self
    }

    /// How [`QuadModel::step`] integrates.
    pub fn integrator(&self) -> Integrator {
        self.integrator
    }

    /// Step length, s.
    pub fn dt_s(&self) -> f64 {
        self.dt_s
    }

    /// kg.
    pub fn mass_kg(&self) -> f64 {
        self.mass_kg
    }

    /// kg m², body axes about the centre of mass.
    pub fn inertia_b(&self) -> &Mat3 {
        &self.inertia_b
    }

    /// World gravity vector, m/s².
    pub fn gravity_w(&self) -> Vec3 {
        self.gravity_w
    }

    /// Upper bounds of the control box, rad/s (lower bounds are 0).
    pub fn max_speed(&self) -> &Control {
        &self.max_speed
    }

    /// Body force (N) per squared rotor speed, columns in motor order.
    pub fn force_per_sq(&self) -> &Matrix3x4<f64> {
        &self.force_per_sq
    }

    /// Body torque (N m) per squared rotor speed, columns in motor order.
    pub fn torque_per_sq(&self) -> &Matrix3x4<f64> {
        &self.torque_per_sq
    }

    /// Which torque equations the model uses.
    pub fn layout(&self) -> TorqueLayout {
        self.layout
    }

    /// True when the rotor speeds lag their commands (otherwise w⁺ = u).
    pub fn has_motor_lag(&self) -> bool {
        self.lag_up.iter().chain(self.lag_down.iter()).any(|l| l.inv_tau > 0.0)
    }

    /// Common rotor speed that balances weight level in still air, rad/s.
    pub fn hover_speed(&self) -> f64 {
        self.hover_speed
    }

    /// Rotor commands that hover.
    pub fn hover_control(&self) -> Control {
        Control::repeat(self.hover_speed)
    }

    /// Hovering at `p_w` (rotors at hover speed).
    pub fn hover_state(&self, p_w: Vec3) -> QuadState {
        QuadState::at_rest(p_w, self.hover_speed)
    }

    /// Squared-speed map to [collective thrust along body z; τx; τy; τz] (rows), for allocation.
    pub fn thrust_torque_map(&self) -> Matrix4<f64> {
        let mut m = Matrix4::zeros();
        m.row_mut(0).copy_from(&self.force_per_sq.row(2));
        m.fixed_rows_mut::<3>(1).copy_from(&self.torque_per_sq);
        m
    }
}

struct AssembleArgs {
    dt_s: f64,
    mass_kg: f64,
    inertia_b: Mat3,
    inertia_inv_b: Mat3,
    gravity: f64,
    force_per_sq: Matrix3x4<f64>,
    torque_per_sq: Matrix3x4<f64>,
    momentum_per_speed: Matrix3x4<f64>,
    linear_drag_b: Vec3,
    angular_drag_b: Vec3,
    max_speed: Control,
    lag_up: [LagConsts; 4],
    lag_down: [LagConsts; 4],
    layout: TorqueLayout,
}
