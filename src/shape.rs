//! Collision geometry shared by vehicles (from URDF `<collision>`) and world obstacles, plus
//! triangle-mesh loading from OBJ (tobj) and STL (stl_io). Sizes in metres; cylinders and
//! capsules have their axis along local z, as in URDF.

use std::path::{Path, PathBuf};

use crate::math::{Transform, Vec3};

/// Why a geometry is not a usable collision shape.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GeometryError {
    /// A size (named as in the files: `size.x`, `radius`, `length`) that is not positive.
    #[error("{field} = {value}: must be finite and positive")]
    NotPositive {
        /// The size's name.
        field: &'static str,
        /// Its value, m.
        value: f64,
    },
    /// A mesh without a single triangle.
    #[error("mesh has no triangles")]
    NoTriangles,
    /// A mesh vertex with a NaN or infinite coordinate.
    #[error("mesh has a non-finite vertex")]
    NonFiniteVertex,
    /// A mesh triangle whose vertex index is out of range.
    #[error("mesh triangle refers to a missing vertex")]
    MissingVertex,
}

/// Why a mesh file could not be loaded.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    /// The file's extension is neither `.obj` nor `.stl`.
    #[error("{}: unsupported mesh format {extension:?} (use .obj or .stl)", .path.display())]
    Format {
        /// The mesh file.
        path: PathBuf,
        /// Its extension as found.
        extension: String,
    },
    /// The file could not be opened or parsed.
    #[error("{}: cannot read {format}: {source}", .path.display())]
    Read {
        /// The mesh file.
        path: PathBuf,
        /// The format it was read as (`OBJ` or `STL`).
        format: &'static str,
        /// The reader's error.
        #[source]
        source: Box<dyn std::error::Error + Send + Sync>,
    },
    /// The file was read but is not a usable collision mesh.
    #[error("{}: {source}", .path.display())]
    Invalid {
        /// The mesh file.
        path: PathBuf,
        /// What is wrong with the mesh.
        #[source]
        source: GeometryError,
    },
}

/// A collision shape in its own local frame.
#[derive(Debug, Clone, PartialEq)]
pub enum Geometry {
    /// Box with half extents along x, y, z (m).
    Box {
        /// Half extents along x, y, z, m.
        half_extents: Vec3,
    },
    /// Sphere about the local origin.
    Sphere {
        /// Radius, m.
        radius: f64,
    },
    /// Cylinder about local z; `half_length` is half the full length (m).
    Cylinder {
        /// Radius, m.
        radius: f64,
        /// Half the full length, m.
        half_length: f64,
    },
    /// Capsule about local z; `half_length` is half the length of the cylindrical part (m).
    Capsule {
        /// Radius of the cylinder and the hemispherical caps, m.
        radius: f64,
        /// Half the length of the cylindrical part, m.
        half_length: f64,
    },
    /// Triangle mesh (already scaled), vertices in metres.
    Mesh {
        /// Vertex positions in the local frame, m.
        vertices: Vec<Vec3>,
        /// Triangles as indices into `vertices`.
        triangles: Vec<[u32; 3]>,
    },
}

/// A shape placed in a parent frame (vehicle body frame, or world for obstacles).
#[derive(Debug, Clone, PartialEq)]
pub struct PlacedShape {
    /// The URDF collision's name (default `link/collisionK`) or the obstacle's name.
    pub name: String,
    /// Pose of the shape's local frame in the parent frame.
    pub pose: Transform,
    /// The shape in its local frame.
    pub geometry: Geometry,
}

impl Geometry {
    /// Checks that every size is finite and positive and a mesh has triangles; the message
    /// names the offending field.
    pub fn validate(&self) -> Result<(), GeometryError> {
        let positive = |field: &'static str, value: f64| {
            if value.is_finite() && value > 0.0 {
                Ok(())
            } else {
                Err(GeometryError::NotPositive { field, value })
            }
        };
        match self {
            Geometry::Box { half_extents } => {
                for (field, v) in ["size.x", "size.y", "size.z"].into_iter().zip(half_extents.iter()) {
                    positive(field, 2.0 * v)?;
                }
                Ok(())
            }
            Geometry::Sphere { radius } => positive("radius", *radius),
            Geometry::Cylinder { radius, half_length } | Geometry::Capsule { radius, half_length } => {
                positive("radius", *radius)?;
                positive("length", 2.0 * half_length)
            }
            Geometry::Mesh { vertices, triangles } => {
                if triangles.is_empty() {
                    return Err(GeometryError::NoTriangles);
                }
                if vertices.iter().any(|v| !v.iter().all(|c| c.is_finite())) {
                    return Err(GeometryError::NonFiniteVertex);
                }
                let n = vertices.len() as u32;
                if triangles.iter().flatten().any(|&i| i >= n) {
                    return Err(GeometryError::MissingVertex);
                }
                Ok(())
            }
        }
    }
}

/// Loads a triangle mesh from an `.obj` or `.stl` file and scales it per axis.
pub fn load_mesh(path: &Path, scale: Vec3) -> Result<Geometry, MeshError> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.to_ascii_lowercase())
        .unwrap_or_default();
    let (vertices, triangles) = match ext.as_str() {
        "obj" => load_obj(path)?,
        "stl" => load_stl(path)?,
        other => {
            return Err(MeshError::Format {
                path: path.to_path_buf(),
                extension: other.to_string(),
            })
        }
    };
    let vertices = vertices.into_iter().map(|v| v.component_mul(&scale)).collect();
    let mesh = Geometry::Mesh { vertices, triangles };
    mesh.validate().map_err(|source| MeshError::Invalid {
        path: path.to_path_buf(),
        source,
    })?;
    Ok(mesh)
}

type MeshData = (Vec<Vec3>, Vec<[u32; 3]>);

fn read_error(path: &Path, format: &'static str, e: impl std::error::Error + Send + Sync + 'static) -> MeshError {
    MeshError::Read {
        path: path.to_path_buf(),
        format,
        source: Box::new(e),
    }
}

fn load_obj(path: &Path) -> Result<MeshData, MeshError> {
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ..Default::default()
    };
    let (models, _) = tobj::load_obj(path, &options).map_err(|e| read_error(path, "OBJ", e))?;
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for model in models {
        let base = vertices.len() as u32;
        let m = model.mesh;
        vertices.extend(
            m.positions
                .chunks_exact(3)
                .map(|p| Vec3::new(p[0] as f64, p[1] as f64, p[2] as f64)),
        );
        triangles.extend(
            m.indices
                .chunks_exact(3)
                .map(|t| [base + t[0], base + t[1], base + t[2]]),
        );
    }
    Ok((vertices, triangles))
}

fn load_stl(path: &Path) -> Result<MeshData, MeshError> {
    let mut file = std::fs::File::open(path).map_err(|e| read_error(path, "STL", e))?;
    let mesh = stl_io::read_stl(&mut file).map_err(|e| read_error(path, "STL", e))?;
    let vertices = mesh
        .vertices
        .iter()
        .map(|v| Vec3::new(v[0] as f64, v[1] as f64, v[2] as f64))
        .collect();
    let triangles = mesh
        .faces
        .iter()
        .map(|f| [f.vertices[0] as u32, f.vertices[1] as u32, f.vertices[2] as u32])
        .collect();
    Ok((vertices, triangles))
}
