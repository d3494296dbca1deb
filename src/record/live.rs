//! Live view in Foxglove: a WebSocket server speaking the Foxglove protocol (the `foxglove` SDK
//! crate). Open Foxglove, "Open connection", `ws://127.0.0.1:8765`, and add a 3D panel:
//! - `/tf` (`foxglove.FrameTransforms`): each vehicle's pose, world → `<vehicle>/base_link`;
//! - `/scene` (`foxglove.SceneUpdate`): the ground, the world's obstacles (boxes, spheres,
//!   cylinders, capsules as cylinders, meshes as triangle lists) and each vehicle drawn in its
//!   own frame (body and rotor discs, counter-clockwise rotors blue, clockwise red).
//!
//! Poses go out at most every [`POSE_PERIOD`] of wall time per vehicle and the scene every
//! [`SCENE_PERIOD`] (so a client that connects late gets it), or with the poses while a scripted
//! event moves an obstacle: a lockstep run at 30× real time is not slowed by its viewer, and
//! nothing here feeds back into the run. Each view has its own
//! SDK context, so views (and tests) in one process never see each other's channels.

use std::net::SocketAddr;
use std::time::{Duration, Instant};

use foxglove::messages::{
    Color, CubePrimitive, CylinderPrimitive, FrameTransform, FrameTransforms, Point3, Pose, Quaternion, SceneEntity,
    SceneUpdate, SpherePrimitive, Timestamp, TriangleListPrimitive, Vector3,
};
use foxglove::{Channel, ChannelBuilder, Context, WebSocketServer, WebSocketServerHandle};

use crate::math::{Quat, Transform, Vec3};
use crate::model::{Spin, VehicleModel};
use crate::shape::Geometry;
use crate::world::WorldModel;

/// Where Foxglove connects by default.
pub const DEFAULT_ADDRESS: &str = "127.0.0.1:8765";
/// Wall time between two poses of one vehicle (50 Hz).
pub const POSE_PERIOD: Duration = Duration::from_millis(20);
/// Wall time between two scene messages.
pub const SCENE_PERIOD: Duration = Duration::from_secs(1);
/// Half the side of the ground plane drawn, m.
const GROUND_HALF_SIDE_M: f64 = 20.0;
const OBSTACLE_COLOR: Option<Color> = Some(Color {
    r: 0.8,
    g: 0.7,
    b: 0.5,
    a: 0.9,
});

/// A running Foxglove WebSocket server for one world: created by [`LiveView::start`], fed poses as
/// the run goes, stopped when dropped. Throttled to wall time so it never slows the run.
pub struct LiveView {
    server: Option<WebSocketServerHandle>,
    /// The SDK context of this view's channels (the server holds it only weakly).
    _context: std::sync::Arc<Context>,
    address: SocketAddr,
    tf: Channel<FrameTransforms>,
    scene: Channel<SceneUpdate>,
    scene_message: SceneUpdate,
    frames: Vec<String>,
    last_pose: Vec<Option<Instant>>,
    last_scene: Option<Instant>,
    /// Obstacles a scripted event moves: world index, their entity in `scene_message`, geometry
    /// and the pose drawn.
    movable: Vec<MovableObstacle>,
    /// A movable obstacle was redrawn since the last scene message.
    scene_changed: bool,
}

struct MovableObstacle {
    index: usize,
    entity: usize,
    geometry: Geometry,
    drawn: Transform,
}

impl LiveView {
    /// Serves the view of `world` on `address` (port 0: any free port, see [`LiveView::address`]).
    pub fn start(address: SocketAddr, world: &WorldModel) -> Result<LiveView, super::RecordError> {
        let context = Context::new();
        let tf = ChannelBuilder::new("/tf").context(&context).build::<FrameTransforms>();
        let scene = ChannelBuilder::new("/scene").context(&context).build::<SceneUpdate>();
        let server = WebSocketServer::new()
            .name("rotorsim")
            .bind(address.ip().to_string(), address.port())
            .context(&context)
            .start_blocking()
            .map_err(|e| super::RecordError::Live {
                address,
                source: Box::new(e),
            })?;
        let address = SocketAddr::new(address.ip(), server.port());
        let frames = world
            .vehicles()
            .iter()
            .map(|v| format!("{}/base_link", v.name))
            .collect();
        let scene_message = scene_of(world);
        let movable = world
            .obstacles()
            .iter()
            .enumerate()
            .filter(|(_, o)| o.movable)
            .filter_map(|(index, o)| {
                let entity = scene_message.entities.iter().position(|e| e.id == o.shape.name)?;
                Some(MovableObstacle {
                    index,
                    entity,
                    geometry: o.shape.geometry.clone(),
                    drawn: o.shape.pose,
                })
            })
            .collect();
        Ok(LiveView {
            server: Some(server),
            _context: context,
            address,
            tf,
            scene,
            scene_message,
            frames,
            last_pose: vec![None; world.vehicles().len()],
            last_scene: None,
            movable,
            scene_changed: false,
        })
    }

    /// The address clients connect to.
    pub fn address(&self) -> SocketAddr {
        self.address
    }

    /// Connected clients.
    pub fn clients(&self) -> usize {
        self.server.as_ref().map_or(0, |s| s.client_count())
    }

    /// Redraws the obstacles that scripted events move where `pose_of` (world index → pose)
    /// puts them now; a change goes out with the next pose, at most every [`POSE_PERIOD`].
    pub fn update_obstacles(&mut self, pose_of: impl Fn(usize) -> Transform) {
        for m in &mut self.movable {
            let pose = pose_of(m.index);
            if m.drawn == pose {
                continue;
            }
            m.drawn = pose;
            let e = &mut self.scene_message.entities[m.entity];
            *e = SceneEntity {
                frame_id: e.frame_id.clone(),
                id: e.id.clone(),
                ..Default::default()
            };
            add_geometry(e, &m.geometry, &pose, OBSTACLE_COLOR);
            self.scene_changed = true;
        }
    }

    /// One vehicle's pose at simulation time `time_ns`; dropped when the last one of this vehicle
    /// went out less than [`POSE_PERIOD`] ago. The scene goes out with it every
    /// [`SCENE_PERIOD`], or every [`POSE_PERIOD`] while obstacles move.
    pub fn pose(&mut self, vehicle: usize, time_ns: u64, position: &[f64; 3], q_wxyz: &[f64; 4]) {
        let now = Instant::now();
        let period = if self.scene_changed { POSE_PERIOD } else { SCENE_PERIOD };
        if self.last_scene.is_none_or(|t| now - t >= period) {
            self.scene_changed = false;
            self.scene.log(&self.scene_message);
            self.last_scene = Some(now);
        }
        if self.last_pose[vehicle].is_some_and(|t| now - t < POSE_PERIOD) {
            return;
        }
        self.last_pose[vehicle] = Some(now);
        let transform = FrameTransform {
            timestamp: Some(timestamp(time_ns)),
            parent_frame_id: "world".into(),
            child_frame_id: self.frames[vehicle].clone(),
            translation: Some(Vector3 {
                x: position[0],
                y: position[1],
                z: position[2],
            }),
            rotation: Some(Quaternion {
                x: q_wxyz[1],
                y: q_wxyz[2],
                z: q_wxyz[3],
                w: q_wxyz[0],
            }),
        };
        self.tf.log(&FrameTransforms {
            transforms: vec![transform],
        });
    }
}

impl Drop for LiveView {
    fn drop(&mut self) {
        if let Some(server) = self.server.take() {
            server.stop().wait_blocking();
        }
    }
}

fn timestamp(time_ns: u64) -> Timestamp {
    Timestamp::new((time_ns / 1_000_000_000) as u32, (time_ns % 1_000_000_000) as u32)
}

fn color(r: f64, g: f64, b: f64, a: f64) -> Option<Color> {
    Some(Color { r, g, b, a })
}

fn pose(t: &Transform) -> Option<Pose> {
    let q = t.rotation;
    Some(Pose {
        position: Some(Vector3 {
            x: t.translation.x,
            y: t.translation.y,
            z: t.translation.z,
        }),
        orientation: Some(Quaternion {
            x: q.i,
            y: q.j,
            z: q.k,
            w: q.w,
        }),
    })
}

fn size(x: f64, y: f64, z: f64) -> Option<Vector3> {
    Some(Vector3 { x, y, z })
}

/// Adds `geometry` placed at `at` to `entity`.
fn add_geometry(entity: &mut SceneEntity, geometry: &Geometry, at: &Transform, rgba: Option<Color>) {
    match geometry {
        Geometry::Box { half_extents: h } => entity.cubes.push(CubePrimitive {
            pose: pose(at),
            size: size(2.0 * h.x, 2.0 * h.y, 2.0 * h.z),
            color: rgba,
        }),
        Geometry::Sphere { radius } => {
            let d = 2.0 * radius;
            entity.spheres.push(SpherePrimitive {
                pose: pose(at),
                size: size(d, d, d),
                color: rgba,
            })
        }
        // A capsule is drawn as the cylinder through its caps.
        Geometry::Cylinder { radius, half_length } | Geometry::Capsule { radius, half_length } => {
            let extra = if matches!(geometry, Geometry::Capsule { .. }) {
                *radius
            } else {
                0.0
            };
            let d = 2.0 * radius;
            entity.cylinders.push(CylinderPrimitive {
                pose: pose(at),
                size: size(d, d, 2.0 * (half_length + extra)),
                bottom_scale: 1.0,
                top_scale: 1.0,
                color: rgba,
            })
        }
        Geometry::Mesh { vertices, triangles } => entity.triangles.push(TriangleListPrimitive {
            pose: pose(at),
            points: triangles
                .iter()
                .flatten()
                .map(|&i| {
                    let v = vertices[i as usize];
                    Point3 { x: v.x, y: v.y, z: v.z }
                })
                .collect(),
            color: rgba,
            ..Default::default()
        }),
    }
}

fn vehicle_entity(name: &str, model: &VehicleModel) -> SceneEntity {
    let mut e = SceneEntity {
        frame_id: format!("{name}/base_link"),
        id: name.into(),
        ..Default::default()
    };
    let grey = color(0.3, 0.3, 0.3, 1.0);
    for c in &model.collision {
        add_geometry(&mut e, &c.geometry, &c.pose, grey);
    }
    let arm = model
        .rotors
        .iter()
        .map(|r| (r.position_b - model.com_b).xy().norm())
        .fold(0.0, f64::max);
    let disc = Geometry::Cylinder {
        radius: 0.4 * arm.max(0.05),
        half_length: 0.005,
    };
    for r in &model.rotors {
        let spin = match r.spin {
            Spin::Ccw => color(0.2, 0.4, 1.0, 0.6),
            Spin::Cw => color(1.0, 0.3, 0.2, 0.6),
        };
        let at = Transform {
            rotation: Quat::rotation_between(&Vec3::z(), &r.axis_b).unwrap_or_else(Quat::identity),
            translation: r.position_b,
        };
        add_geometry(&mut e, &disc, &at, spin);
    }
    e
}

/// The static scene: ground, obstacles (at their initial poses), vehicles in their own frames.
fn scene_of(world: &WorldModel) -> SceneUpdate {
    let mut entities = Vec::new();
    if let Some(g) = &world.ground() {
        let mut e = SceneEntity {
            frame_id: "world".into(),
            id: "ground".into(),
            ..Default::default()
        };
        let slab = Geometry::Box {
            half_extents: Vec3::new(GROUND_HALF_SIDE_M, GROUND_HALF_SIDE_M, 0.005),
        };
        let at = Transform {
            rotation: Quat::identity(),
            translation: Vec3::new(0.0, 0.0, g.height - 0.005),
        };
        add_geometry(&mut e, &slab, &at, color(0.45, 0.55, 0.45, 1.0));
        entities.push(e);
    }
    for o in world.obstacles() {
        let mut e = SceneEntity {
            frame_id: "world".into(),
            id: o.shape.name.clone(),
            ..Default::default()
        };
        add_geometry(&mut e, &o.shape.geometry, &o.shape.pose, OBSTACLE_COLOR);
        entities.push(e);
    }
    for v in world.vehicles() {
        entities.push(vehicle_entity(&v.name, &v.model));
    }
    SceneUpdate {
        deletions: Vec::new(),
        entities,
    }
}

/// The entities the scene of `world` holds, by id (for tests and diagnostics).
pub fn scene_entity_ids(world: &WorldModel) -> Vec<String> {
    scene_of(world).entities.into_iter().map(|e| e.id).collect()
}
