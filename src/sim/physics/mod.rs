//! The only file that touches rapier. rotorsim's own types (nalgebra, f64) are converted to
//! rapier's (glam DVec3/DQuat of rapier3d-f64) here and nowhere else.
//!
//! # How the step is split between rotorsim and rapier
//! rapier never sees a force: gravity is zero in rapier and rotorsim computes every motion
//! itself (see `sim::step`). In free flight rotorsim integrates the step with RK4 and hands
//! rapier the constant velocities that carry the body exactly to the RK4 pose; rapier's drift
//! (x += dt·v, q ← normalise((1, ½ω dt) ⊗ q)) then lands on it, and rapier only detects
//! collisions. In contact rotorsim applies a symplectic-Euler velocity kick and rapier's solver
//! corrects it. One solver substep per step (`num_solver_iterations = 1`) keeps the drift
//! exactly one dt long; at 1 kHz that is still four times rapier's default substep rate.
//!
//! # The free-flight fast path
//! A step in which no vehicle can reach anything ([`PhysicsState::plan_free_step`]) skips
//! rapier's pipeline: each body gets the pose rapier's solver would give it, computed with
//! the same floating-point operations (`free_drift`), and its colliders and broad-phase leaf
//! follow so ray casts see it where it is. "Cannot reach anything" is decided on bounds of
//! rapier's own broad phase, so that on a step taken this way rapier would have had no
//! collider pair for the vehicle either: nothing rapier keeps for contacts (pairs, manifolds,
//! warm-start impulses) can differ from a run that never took the fast path, and the first
//! step near something is rapier's as before.

mod free_flight;

use rapier3d::parry::partitioning::{Bvh, BvhBuildStrategy};
use rapier3d::prelude::*;

use free_flight::{LeafReach, Mover, BROAD_PHASE_SKIN_M, CLEARANCE_SLACK_M};
pub use free_flight::{Motion, Plan};

use super::contact::Body;
use crate::math::{Quat, Transform, Vec3};
use crate::shape::{Geometry, PlacedShape};

/// Position-correction passes of rapier's contact solve. rapier's default single pass resolves
/// the four legs of a landing quad one after another: the lopsided impulses tip it over (a
/// level drop from 1 m ends upside down). 16 passes land it level; a body already resting
/// needs few, and the passes are most of the cost of a resting step.
pub const IMPACT_STABILIZATION_ITERATIONS: usize = 16;
pub const RESTING_STABILIZATION_ITERATIONS: usize = 4;

/// Why a shape cannot become a collider.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ShapeError {
    /// A convex mesh collider's hull could not be computed (flat or degenerate mesh).
    #[error("mesh has no volume (convex hull failed)")]
    NoVolume,
    /// parry rejected a triangle mesh (its reason: bad indices, no triangles, …).
    #[error("bad triangle mesh: {0}")]
    TriangleMesh(String),
}

/// A collider's owner, stored in its `user_data`.
fn encode(owner: Body) -> u128 {
    match owner {
        Body::Ground => 0,
        Body::Obstacle(i) => (1u128 << 64) | i as u128,
        Body::Vehicle(i) => (2u128 << 64) | i as u128,
    }
}

fn decode(data: u128) -> Body {
    let index = (data & u64::MAX as u128) as usize;
    match data >> 64 {
        1 => Body::Obstacle(index),
        2 => Body::Vehicle(index),
        _ => Body::Ground,
    }
}

/// Handle of a vehicle body and its colliders.
#[derive(Debug, Clone)]
pub struct VehicleBody {
    body: RigidBodyHandle,
    colliders: Vec<ColliderHandle>,
    /// Where its broad-phase leaf can be, whatever its history (free-flight test).
    reach: LeafReach,
}

/// Handle of an obstacle body.
#[derive(Debug, Clone, Copy)]
pub struct ObstacleBody {
    body: RigidBodyHandle,
    collider: ColliderHandle,
    reach: LeafReach,
}

/// Everything rapier keeps between steps. Cloning it is an exact snapshot.
#[derive(Clone)]
pub struct PhysicsState {
    params: IntegrationParameters,
    islands: IslandManager,
    broad_phase: BroadPhaseBvh,
    narrow_phase: NarrowPhase,
    bodies: RigidBodySet,
    colliders: ColliderSet,
    impulse_joints: ImpulseJointSet,
    multibody_joints: MultibodyJointSet,
    soft_bodies: SoftBodySet,
    ccd: CCDSolver,
    /// The leaves of the fixed colliders (ground, obstacles no event moves), as rapier's
    /// broad phase has them plus slack: the free-flight test's static world.
    fixed_leaves: Bvh,
    /// Obstacles a scripted event may move (kinematic bodies).
    kinematic: Vec<ObstacleBody>,
    /// Vehicles asleep: body, colliders and the pose they sleep at.
    sleepers: Vec<(RigidBodyHandle, Vec<ColliderHandle>, Pose)>,
}

/// rapier's pipeline and the free-flight path's buffers: scratch memory only, rebuilt freely.
pub struct PhysicsScratch {
    pipeline: PhysicsPipeline,
    /// Free-flight step: each vehicle's pose at the end of the step, and the box its leaf
    /// can reach during it.
    poses: Vec<Pose>,
    regions: Vec<Aabb>,
    /// What each region belongs to (vehicles in order, then the kinematic obstacles).
    movers: Vec<Mover>,
    /// Region indices sorted by their lower x (sweep and prune).
    order: Vec<usize>,
    /// Per vehicle: its region met one of a vehicle that is not settled or a moving obstacle.
    near: Vec<bool>,
}

impl Default for PhysicsScratch {
    fn default() -> Self {
        PhysicsScratch {
            pipeline: PhysicsPipeline::new(),
            poses: Vec::new(),
            regions: Vec::new(),
            movers: Vec::new(),
            order: Vec::new(),
            near: Vec::new(),
        }
    }
}

/// One contact of a vehicle collider with something else during the last step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactSample {
    pub other: Body,
    /// Normal impulse of the contact solve this step, N s.
    pub impulse: f64,
    /// Deepest contact point, world, m.
    pub point_w: Vec3,
    /// Contact normal pointing from the vehicle towards the other body.
    pub normal_w: Vec3,
}

fn v(x: &Vec3) -> Vector {
    Vector::new(x.x, x.y, x.z)
}

fn nv(x: Vector) -> Vec3 {
    Vec3::new(x.x, x.y, x.z)
}

fn rot(q: &Quat) -> Rotation {
    Rotation::from_xyzw(q.i, q.j, q.k, q.w)
}

fn nq(q: Rotation) -> Quat {
    Quat::new_normalize(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z))
}

fn pose(t: &Transform) -> Pose {
    Pose::from_parts(v(&t.translation), rot(&t.rotation))
}

/// rapier shape for a geometry, with the local offset that puts its axis where URDF wants it.
fn shape(g: &Geometry, dynamic: bool) -> Result<(SharedShape, Pose), ShapeError> {
    let none = Pose::IDENTITY;
    Ok(match g {
        Geometry::Box { half_extents: h } => (SharedShape::cuboid(h.x, h.y, h.z), none),
        Geometry::Sphere { radius } => (SharedShape::ball(*radius), none),
        Geometry::Cylinder { radius, half_length } => {
            // parry's cylinder stands along y; URDF's along z.
            let turn = Pose::from_rotation(Rotation::from_rotation_x(std::f64::consts::FRAC_PI_2));
            (SharedShape::cylinder(*half_length, *radius), turn)
        }
        Geometry::Capsule { radius, half_length } => (SharedShape::capsule_z(*half_length, *radius), none),
        Geometry::Mesh { vertices, triangles } => {
            let pts: Vec<Vector> = vertices.iter().map(v).collect();
            let s = if dynamic {
                SharedShape::convex_hull(&pts).ok_or(ShapeError::NoVolume)?
            } else {
                SharedShape::trimesh(pts, triangles.clone()).map_err(|e| ShapeError::TriangleMesh(format!("{e:?}")))?
            };
            (s, none)
        }
    })
}

impl PhysicsState {
    pub fn new(dt_s: f64) -> Self {
        let params = IntegrationParameters {
            dt: dt_s,
            num_solver_iterations: 1,
            // Resting penetration tolerance: 0.2 mm instead of rapier's 5 mm game default.
            normalized_allowed_linear_error: 2e-4,
            num_internal_stabilization_iterations: IMPACT_STABILIZATION_ITERATIONS,
            ..IntegrationParameters::default()
        };
        PhysicsState {
            params,
            islands: IslandManager::new(),
            broad_phase: BroadPhaseBvh::new(),
            narrow_phase: NarrowPhase::new(),
            bodies: RigidBodySet::new(),
            colliders: ColliderSet::new(),
            impulse_joints: ImpulseJointSet::new(),
            multibody_joints: MultibodyJointSet::new(),
            soft_bodies: SoftBodySet::new(),
            ccd: CCDSolver::new(),
            fixed_leaves: Bvh::new(),
            kinematic: Vec::new(),
            sleepers: Vec::new(),
        }
    }

    /// The ground: its top face at height `z`. A 20 km square slab rather than a half-space:
    /// a half-space's infinite bounding box pairs it with every collider in the broad phase,
    /// so the narrow phase would compute vehicle–ground manifolds every step even at altitude.
    pub fn add_ground(&mut self, z: f64, friction: f64, restitution: f64) {
        const HALF_SIZE: f64 = 10_000.0;
        const HALF_DEPTH: f64 = 10.0;
        let body = self
            .bodies
            .insert(RigidBodyBuilder::fixed().translation(Vector::new(0.0, 0.0, z - HALF_DEPTH)));
        let c = ColliderBuilder::cuboid(HALF_SIZE, HALF_SIZE, HALF_DEPTH)
            .friction(friction)
            .restitution(restitution)
            .user_data(encode(Body::Ground));
        self.colliders.insert_with_parent(c, body, &mut self.bodies);
    }

    pub fn add_obstacle(
        &mut self,
        index: usize,
        s: &PlacedShape,
        friction: f64,
        restitution: f64,
        movable: bool,
    ) -> Result<ObstacleBody, ShapeError> {
        let builder = if movable {
            RigidBodyBuilder::kinematic_position_based()
        } else {
            RigidBodyBuilder::fixed()
        };
        let body = self.bodies.insert(builder.pose(pose(&s.pose)));
        let (sh, offset) = shape(&s.geometry, false)?;
        let local = sh.compute_aabb(&offset);
        let c = ColliderBuilder::new(sh)
            .position(offset)
            .friction(friction)
            .restitution(restitution)
            .user_data(encode(Body::Obstacle(index)));
        let collider = self.colliders.insert_with_parent(c, body, &mut self.bodies);
        let ob = ObstacleBody {
            body,
            collider,
            reach: LeafReach::of(&local, self.params.prediction_distance()),
        };
        if movable {
            self.kinematic.push(ob);
        }
        Ok(ob)
    }

    /// Adds a vehicle as one dynamic body: mass and full inertia from the model, colliders
    /// massless, no rapier gravity or gyroscopic term (rotorsim applies both), never asleep.
    pub fn add_vehicle(
        &mut self,
        index: usize,
        base_pose: &Transform,
        mass: f64,
        com_b: &Vec3,
        inertia_b: &crate::math::Mat3,
        shapes: &[PlacedShape],
    ) -> Result<VehicleBody, (String, ShapeError)> {
        let i = inertia_b;
        let inertia = Matrix::from_cols(
            Vector::new(i[(0, 0)], i[(1, 0)], i[(2, 0)]),
            Vector::new(i[(0, 1)], i[(1, 1)], i[(2, 1)]),
            Vector::new(i[(0, 2)], i[(1, 2)], i[(2, 2)]),
        );
        let mprops = MassProperties::with_inertia_matrix(v(com_b), mass, inertia);
        let rb = RigidBodyBuilder::dynamic()
            .pose(pose(base_pose))
            .additional_mass_properties(mprops)
            .gravity_scale(0.0)
            .gyroscopic_forces_enabled(false)
            .can_sleep(false)
            .user_data(encode(Body::Vehicle(index)));
        let body = self.bodies.insert(rb);
        // One compound collider: one broad-phase proxy and one contact pair per neighbour.
        let mut parts = Vec::with_capacity(shapes.len());
        for s in shapes {
            let (sh, offset) = shape(&s.geometry, true).map_err(|e| (s.name.clone(), e))?;
            parts.push((pose(&s.pose) * offset, sh));
        }
        let mut colliders = Vec::new();
        let mut local = Aabb::new(Vector::ZERO, Vector::ZERO);
        if !parts.is_empty() {
            let compound = SharedShape::compound(parts);
            local = compound.compute_local_aabb();
            let c = ColliderBuilder::new(compound)
                .density(0.0)
                .friction(0.8)
                .user_data(encode(Body::Vehicle(index)));
            colliders.push(self.colliders.insert_with_parent(c, body, &mut self.bodies));
        }
        Ok(VehicleBody {
            body,
            colliders,
            reach: LeafReach::of(&local, self.params.prediction_distance()),
        })
    }

    /// Pose of the vehicle's base link frame in the world.
    pub fn base_pose(&self, vb: &VehicleBody) -> (Vec3, Quat) {
        let p = self.bodies[vb.body].position();
        (nv(p.translation), nq(p.rotation))
    }

    /// Velocity of the centre of mass and angular velocity, both world frame.
    pub fn velocity(&self, vb: &VehicleBody) -> (Vec3, Vec3) {
        let b = &self.bodies[vb.body];
        (nv(b.linvel()), nv(b.angvel()))
    }

    pub fn set_velocity(&mut self, vb: &VehicleBody, v_com_w: &Vec3, omega_w: &Vec3) {
        let b = &mut self.bodies[vb.body];
        b.set_linvel(v(v_com_w), true);
        b.set_angvel(v(omega_w), true);
    }

    /// Teleports a vehicle (base link pose).
    pub fn set_base_pose(&mut self, vb: &VehicleBody, t: &Transform) {
        self.bodies[vb.body].set_position(pose(t), true);
    }

    pub fn obstacle_pose(&self, ob: &ObstacleBody) -> Transform {
        let p = self.bodies[ob.body].position();
        Transform {
            rotation: nq(p.rotation),
            translation: nv(p.translation),
        }
    }

    /// Where a kinematic obstacle is at the end of the next step.
    pub fn set_obstacle_target(&mut self, ob: &ObstacleBody, t: &Transform) {
        self.bodies[ob.body].set_next_kinematic_position(pose(t));
    }

    /// Builds the broad and narrow phase for the bodies as placed, so ray casts work before
    /// the first step (a rangefinder's sample at t = 0), and the free-flight test's static
    /// world. Call once, after every body was added.
    pub fn prepare_queries(&mut self) {
        let half_prediction = self.params.prediction_distance() / 2.0;
        let fixed: Vec<Aabb> = self
            .colliders
            .iter()
            .filter(|(_, co)| co.parent().is_some_and(|b| self.bodies[b].is_fixed()))
            .map(|(_, co)| {
                co.compute_collision_aabb(half_prediction)
                    .loosened(BROAD_PHASE_SKIN_M + CLEARANCE_SLACK_M)
            })
            .collect();
        self.fixed_leaves = Bvh::from_leaves(BvhBuildStrategy::default(), &fixed);
        let mut pipeline = CollisionPipeline::new();
        pipeline.step(
            self.params.prediction_distance(),
            &mut self.islands,
            &mut self.broad_phase,
            &mut self.narrow_phase,
            &mut self.bodies,
            &mut self.colliders,
            &(),
            &(),
        );
    }

    /// Drift, collision detection and contact solve for one step; `settled`: every body in
    /// contact was already resting, so the cheaper correction suffices.
    pub fn step(&mut self, scratch: &mut PhysicsScratch, settled: bool) {
        self.params.num_internal_stabilization_iterations = if settled {
            RESTING_STABILIZATION_ITERATIONS
        } else {
            IMPACT_STABILIZATION_ITERATIONS
        };
        scratch.pipeline.step(
            Vector::ZERO,
            &self.params,
            &mut self.islands,
            &mut self.broad_phase,
            &mut self.narrow_phase,
            &mut self.bodies,
            &mut self.colliders,
            &mut self.impulse_joints,
            &mut self.multibody_joints,
            &mut self.soft_bodies,
            &mut self.ccd,
            &(),
            &(),
        );
        self.hold_sleepers();
    }

    /// Contacts of a vehicle's colliders that carried impulse in the last step, in a stable
    /// order (collider order, then rapier's pair order).
    pub fn contacts(&self, vb: &VehicleBody, out: &mut Vec<ContactSample>) {
        out.clear();
        for &ch in &vb.colliders {
            for pair in self.narrow_phase.contact_pairs_with(ch) {
                let impulse = pair.total_impulse_magnitude();
                if impulse <= 0.0 {
                    continue;
                }
                let (mine, theirs, sign) = if pair.collider1 == ch {
                    (pair.collider1, pair.collider2, 1.0)
                } else {
                    (pair.collider2, pair.collider1, -1.0)
                };
                let _ = mine;
                let other = decode(self.colliders[theirs].user_data);
                let (point_w, normal_w) = match pair.find_deepest_contact() {
                    Some((m, c)) => {
                        let c1 = &self.colliders[pair.collider1];
                        (nv(c1.position() * c.local_p1), nv(m.data.normal) * sign)
                    }
                    None => (Vec3::zeros(), Vec3::zeros()),
                };
                out.push(ContactSample {
                    other,
                    impulse,
                    point_w,
                    normal_w,
                });
            }
        }
    }

    /// The deepest overlap of a vehicle's colliders with anything else as placed now, when it
    /// is deeper than `tolerance` (m): (what it overlaps, depth). Needs the narrow phase
    /// (`prepare_queries` or a step). A vehicle wholly inside a hollow triangle mesh touches no
    /// triangle, so it is not seen.
    pub fn deepest_overlap(&self, vb: &VehicleBody, tolerance: f64) -> Option<(Body, f64)> {
        let mut deepest: Option<(Body, f64)> = None;
        for &ch in &vb.colliders {
            for pair in self.narrow_phase.contact_pairs_with(ch) {
                let theirs = if pair.collider1 == ch {
                    pair.collider2
                } else {
                    pair.collider1
                };
                let depth = pair.find_deepest_contact().map_or(0.0, |(_, c)| -c.dist);
                if depth > tolerance && deepest.is_none_or(|(_, d)| depth > d) {
                    deepest = Some((decode(self.colliders[theirs].user_data), depth));
                }
            }
        }
        deepest
    }

    /// First hit of a ray from `origin_w` along unit `dir_w` within `max_range` (m), ignoring
    /// the given vehicle's own colliders.
    pub fn cast_ray(
        &self,
        origin_w: &Vec3,
        dir_w: &Vec3,
        max_range: f64,
        exclude: Option<&VehicleBody>,
    ) -> Option<f64> {
        let mut filter = QueryFilter::default();
        if let Some(vb) = exclude {
            filter = filter.exclude_rigid_body(vb.body);
        }
        let qp = self.broad_phase.as_query_pipeline(
            self.narrow_phase.query_dispatcher(),
            &self.bodies,
            &self.colliders,
            filter,
        );
        let ray = Ray::new(v(origin_w), v(dir_w));
        qp.cast_ray(&ray, max_range, true).map(|(_, toi)| toi)
    }
}
