//! The free-flight fast path and the bodies asleep at rest, rapier's side.
//!
//! A step is planned in two parts: [`PhysicsState::plan_free_step`] says whether every awake
//! vehicle is out of reach of everything (then [`PhysicsState::apply_free_step`] moves the
//! bodies without rapier's pipeline) and which sleeping vehicles something comes near (they
//! must wake before rapier's step). Reach is judged on bounds of rapier's own broad-phase
//! leaves ([`LeafReach`]): two colliders can only form a pair when their leaves overlap, so on
//! a step the fast path takes rapier would have had no pair for the vehicle either.

use rapier3d::prelude::*;

use super::{ObstacleBody, PhysicsScratch, PhysicsState, VehicleBody};
use crate::math::Vec3;

/// rapier's broad-phase change-detection skin (`BroadPhaseBvh::CHANGE_DETECTION_FACTOR` ×
/// length unit 1 m): a collider's leaf is its AABB fattened by this, kept until the AABB
/// leaves it.
pub(super) const BROAD_PHASE_SKIN_M: f64 = 0.04;

/// Slack on every free-flight bound (m), far above rounding.
pub(super) const CLEARANCE_SLACK_M: f64 = 1e-3;

/// rapier's solver caps a body's rotation to this per step (`MAX_ROTATION` of the staged
/// island solver), rad.
const SOLVER_MAX_ROTATION_RAD: f64 = std::f64::consts::FRAC_PI_4;

/// How a vehicle moves in the step being planned.
#[derive(Debug, Clone, Copy)]
pub enum Motion {
    /// Asleep at rest: a fixed body in rapier until it wakes.
    Asleep,
    /// Awake, drifting with these velocities over the step (centre of mass, angular; world
    /// frame, m/s and rad/s); `settled`: resting as a sleeper would (it neither wakes a
    /// sleeper nor keeps one awake).
    Drift {
        v_com_w: Vec3,
        omega_w: Vec3,
        settled: bool,
    },
}

/// A cube, fixed to a moving body, that contains the body's broad-phase leaf whatever the
/// leaf's history: the leaf is the collider's AABB at some earlier pose, loosened by half the
/// prediction distance and the skin, and it still contains the AABB now, so it lies within
/// twice its own half-width of the centre of the collider's local bounding box.
#[derive(Debug, Clone, Copy)]
pub(super) struct LeafReach {
    /// Centre of the collider's bounding box, body frame, m.
    center_b: Vector,
    /// Half-width of the cube around that centre, m.
    half_width_m: f64,
}

impl LeafReach {
    pub(super) fn of(local: &Aabb, prediction_m: f64) -> LeafReach {
        let half = local.half_extents().length();
        LeafReach {
            center_b: local.center(),
            half_width_m: 2.0 * (half + prediction_m / 2.0 + BROAD_PHASE_SKIN_M) + CLEARANCE_SLACK_M,
        }
    }

    /// The box that holds the leaf at both poses of a step.
    fn over(&self, from: &Pose, to: &Pose) -> Aabb {
        let (a, b) = (*from * self.center_b, *to * self.center_b);
        let h = Vector::splat(self.half_width_m);
        Aabb::new(a.min(b) - h, a.max(b) + h)
    }
}

/// What a region of a planned step belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Mover {
    Awake {
        settled: bool,
    },
    Asleep,
    /// A kinematic obstacle, and whether it moves in this step.
    Obstacle {
        moving: bool,
    },
}

fn v(x: &Vec3) -> Vector {
    Vector::new(x.x, x.y, x.z)
}

/// What one planned step found.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Plan {
    /// Every awake vehicle is out of reach of everything: [`PhysicsState::apply_free_step`].
    Free,
    /// rapier must take this step.
    Rapier,
}

impl PhysicsState {
    /// The pose rapier's step gives a body that is in no contact constraint and hits nothing:
    /// the same floating-point operations as its staged island solver (the zero external-force
    /// increment, the speed caps, the linearised rotation about the centre of mass) and its
    /// write-back, so the result is bit-identical to the pipeline's.
    fn free_drift(&self, body: RigidBodyHandle, linvel: Vector, angvel: Vector) -> Pose {
        let rb = &self.bodies[body];
        let dt = self.params.dt;
        // Gravity is zero in rapier and no force is ever applied: the increment is +0 (which
        // turns a -0 velocity component into +0, as the solver's addition does).
        let mut linvel = linvel + Vector::ZERO;
        let mut angvel = angvel + Vector::ZERO;
        let max_lin = self.params.max_linear_velocity();
        if max_lin != Real::MAX {
            let n = linvel.length();
            if n > max_lin {
                linvel *= max_lin / n;
            }
        }
        if !rb.is_fast_rotation_allowed() {
            let max_ang = SOLVER_MAX_ROTATION_RAD * self.params.inv_dt();
            let n = angvel.length();
            if n > max_ang {
                angvel *= max_ang / n;
            }
        }
        let local_com = rb.local_center_of_mass();
        let com = rb.position().prepend_translation(local_com);
        let hang = angvel * (dt * 0.5);
        let rotation = (Rotation::from_xyzw(hang.x, hang.y, hang.z, 1.0) * com.rotation).normalize();
        let translation = com.translation + linvel * dt;
        Pose::from_parts(translation, rotation).prepend_translation(-local_com)
    }

    /// Plans a step for the `n` vehicles (`vehicle(i)`: its body and how it moves). Pushes onto
    /// `wake` every sleeping vehicle whose leaf an awake vehicle's or a moving obstacle's could
    /// reach (it must wake, and then rapier takes the step). [`Plan::Free`] when no awake
    /// vehicle has a collider pair in rapier or could reach another leaf at the start or the
    /// end of the step; the poses it found are kept in `scratch` for
    /// [`PhysicsState::apply_free_step`].
    pub fn plan_free_step<'a>(
        &self,
        scratch: &mut PhysicsScratch,
        n: usize,
        vehicle: impl Fn(usize) -> (&'a VehicleBody, Motion),
        wake: &mut Vec<usize>,
    ) -> Plan {
        let mut free = true;
        scratch.poses.clear();
        scratch.regions.clear();
        scratch.movers.clear();
        for i in 0..n {
            let (vb, motion) = vehicle(i);
            let from = *self.bodies[vb.body].position();
            let to = match motion {
                Motion::Asleep => from,
                Motion::Drift { v_com_w, omega_w, .. } => {
                    let to = self.free_drift(vb.body, v(&v_com_w), v(&omega_w));
                    // A pair in rapier, or a blow-up (rapier's quarantine meets it, as always).
                    free &= to.is_finite()
                        && !vb
                            .colliders
                            .iter()
                            .any(|&ch| self.narrow_phase.contact_pairs_with(ch).next().is_some());
                    to
                }
            };
            let region = vb.reach.over(&from, &to);
            let mover = match motion {
                Motion::Asleep => Mover::Asleep,
                Motion::Drift { settled, .. } => Mover::Awake { settled },
            };
            if mover != Mover::Asleep && free && self.fixed_leaves.intersect_aabb(&region).next().is_some() {
                free = false;
            }
            scratch.poses.push(to);
            scratch.regions.push(region);
            scratch.movers.push(mover);
        }
        // Obstacles events may move: region over this step's motion.
        for ob in &self.kinematic {
            let rb = &self.bodies[ob.body];
            scratch.regions.push(ob.reach.over(rb.position(), rb.next_position()));
            scratch.movers.push(Mover::Obstacle {
                moving: rb.position() != rb.next_position(),
            });
        }
        // Every pair of regions that overlap, by sweep and prune along x: an awake vehicle
        // near anything ends the free step; a vehicle that is not settled or a moving obstacle
        // near a sleeper wakes it, and near an awake vehicle keeps it from falling asleep.
        scratch.near.clear();
        scratch.near.resize(n, false);
        scratch.order.clear();
        scratch.order.extend(0..scratch.regions.len());
        let regions = &scratch.regions;
        scratch
            .order
            .sort_by(|&a, &b| regions[a].mins.x.total_cmp(&regions[b].mins.x).then(a.cmp(&b)));
        for (k, &a) in scratch.order.iter().enumerate() {
            for &b in &scratch.order[k + 1..] {
                if regions[b].mins.x > regions[a].maxs.x {
                    break;
                }
                let (ma, mb) = (scratch.movers[a], scratch.movers[b]);
                let awake = |m: Mover| matches!(m, Mover::Awake { .. });
                let vehicle = |m: Mover| !matches!(m, Mover::Obstacle { .. });
                let stirs = |m: Mover| matches!(m, Mover::Awake { settled: false } | Mover::Obstacle { moving: true });
                let ends_free = awake(ma) || awake(mb);
                let disturbs = (vehicle(ma) && stirs(mb)) || (vehicle(mb) && stirs(ma));
                if !(ends_free || disturbs) || !regions[a].intersects(&regions[b]) {
                    continue;
                }
                free &= !ends_free;
                for (i, mi, other) in [(a, ma, mb), (b, mb, ma)] {
                    if vehicle(mi) && stirs(other) {
                        scratch.near[i] = true;
                        if mi == Mover::Asleep {
                            wake.push(i);
                            free = false;
                        }
                    }
                }
            }
        }
        wake.sort_unstable();
        wake.dedup();
        if free {
            Plan::Free
        } else {
            Plan::Rapier
        }
    }

    /// Whether vehicle `i` was near a vehicle that is not settled or a moving obstacle in the
    /// last planned step (then it must not fall asleep).
    pub fn was_near_a_mover(scratch: &PhysicsScratch, i: usize) -> bool {
        scratch.near.get(i).copied().unwrap_or(false)
    }

    /// Carries out a [`Plan::Free`] step: every awake vehicle to the pose the plan found, every
    /// moving obstacle to its target, colliders and leaves following, as rapier's step would.
    pub fn apply_free_step<'a>(
        &mut self,
        scratch: &PhysicsScratch,
        n: usize,
        vehicle: impl Fn(usize) -> &'a VehicleBody,
    ) {
        let half_prediction = self.params.prediction_distance() / 2.0;
        for i in 0..n {
            if !matches!(scratch.movers[i], Mover::Awake { .. }) {
                continue;
            }
            let vb = vehicle(i);
            self.bodies[vb.body].set_position(scratch.poses[i], false);
            self.follow_body(vb.body, &vb.colliders, half_prediction);
        }
        for k in 0..self.kinematic.len() {
            let ob: ObstacleBody = self.kinematic[k];
            let target = *self.bodies[ob.body].next_position();
            if target != *self.bodies[ob.body].position() {
                self.bodies[ob.body].set_position(target, false);
                self.follow_body(ob.body, &[ob.collider], half_prediction);
            }
        }
    }

    /// Colliders and broad-phase leaves follow a body moved without the pipeline (rapier's own
    /// end-of-step update: collider pose = body pose × pose relative to it, leaf from the
    /// AABB loosened by half the prediction distance).
    fn follow_body(&mut self, body: RigidBodyHandle, colliders: &[ColliderHandle], half_prediction: f64) {
        let pose = *self.bodies[body].position();
        for &ch in colliders {
            let co = &mut self.colliders[ch];
            let local = co.position_wrt_parent().copied().unwrap_or(Pose::IDENTITY);
            co.set_position(pose * local);
            let aabb = co.compute_collision_aabb(half_prediction);
            self.broad_phase.set_aabb(&self.params, ch, aabb);
        }
    }

    /// Puts a vehicle to sleep (a fixed body: rapier's solver leaves it where it is, and what
    /// comes to it meets a wall) or wakes it (dynamic again, at rest).
    pub fn set_asleep(&mut self, vb: &VehicleBody, asleep: bool) {
        self.sleepers.retain(|(b, _, _)| *b != vb.body);
        let rb = &mut self.bodies[vb.body];
        if asleep {
            rb.set_body_type(RigidBodyType::Fixed, false);
            self.sleepers.push((vb.body, vb.colliders.clone(), *rb.position()));
        } else {
            rb.set_body_type(RigidBodyType::Dynamic, true);
            rb.set_linvel(Vector::ZERO, true);
            rb.set_angvel(Vector::ZERO, true);
        }
    }

    /// Keeps sleepers exactly where they fell asleep: in the first step after a body turns
    /// fixed, rapier's solver still integrates it once with zero velocity, which renormalises
    /// its rotation (an ulp), and the fast path, which skips that step, must agree.
    pub(super) fn hold_sleepers(&mut self) {
        let half_prediction = self.params.prediction_distance() / 2.0;
        for k in 0..self.sleepers.len() {
            let (body, pose) = (self.sleepers[k].0, self.sleepers[k].2);
            if *self.bodies[body].position() != pose {
                self.bodies[body].set_position(pose, false);
                let colliders = std::mem::take(&mut self.sleepers[k].1);
                self.follow_body(body, &colliders, half_prediction);
                self.sleepers[k].1 = colliders;
            }
        }
    }
}
