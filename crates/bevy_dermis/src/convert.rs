//! Pure mappings between Bevy's data and dermis's: meshes, lights, the camera. No GPU here.
//!
//! Bevy (glam 0.33) and dermis (glam 0.34) have different glam types, so matrices and
//! vectors cross as arrays.

use std::f32::consts::PI;

use bevy::asset::RenderAssetUsages;
use bevy::math::{Mat4 as BMat4, Vec3 as BVec3};
use bevy::mesh::{Indices, Mesh, PrimitiveTopology, VertexAttributeValues};
use dermis::scene::{Light, LightKind, Mesh as DMesh, Vertex};
use glam::{Mat4, Vec3};

/// A Bevy matrix as dermis's.
pub fn mat4(m: &BMat4) -> Mat4 {
    Mat4::from_cols_array(&m.to_cols_array())
}

/// A Bevy vector as dermis's.
pub fn vec3(v: BVec3) -> Vec3 {
    Vec3::from_array(v.to_array())
}

/// Why a Bevy mesh cannot be skin.
#[derive(Debug, Clone, PartialEq)]
pub struct MeshError(pub String);

impl std::fmt::Display for MeshError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

fn float3(mesh: &Mesh, attr: bevy::mesh::MeshVertexAttribute) -> Option<&[[f32; 3]]> {
    mesh.try_attribute_option(attr).ok().flatten().and_then(VertexAttributeValues::as_float3)
}

fn float2(mesh: &Mesh, attr: bevy::mesh::MeshVertexAttribute) -> Option<&[[f32; 2]]> {
    match mesh.try_attribute_option(attr).ok().flatten() {
        Some(VertexAttributeValues::Float32x2(v)) => Some(v),
        _ => None,
    }
}

/// A Bevy triangle mesh (its CPU data: the asset must keep `RenderAssetUsages::MAIN_WORLD`)
/// as dermis's.
///
/// - Positions and normals as they are (normals are computed where absent).
/// - `UV_0` are the material's UVs; Bevy's v runs down the image (glTF's), dermis's up
///   (OBJ's), so v becomes 1 - v.
/// - `UV_1`, where present, is taken as the light map's (a diffusion atlas: what
///   [`bevy_mesh`] writes); without it the light map uses `UV_0`, and dermis's UV check decides
///   whether an atlas is generated (`dermis::scene::uv::atlas::diffusion_uvs`).
/// - Tangents are recomputed by dermis from the UVs (its convention), which also fills the
///   UV stretch and the culling cones.
pub fn dermis_mesh(mesh: &Mesh) -> Result<DMesh, MeshError> {
    if mesh.primitive_topology() != PrimitiveTopology::TriangleList {
        return Err(MeshError(format!("a {:?} mesh (skin needs a triangle list)", mesh.primitive_topology())));
    }
    let pos = float3(mesh, Mesh::ATTRIBUTE_POSITION)
        .ok_or_else(|| MeshError("no Float32x3 positions (or the asset kept no CPU copy)".into()))?;
    let normals = float3(mesh, Mesh::ATTRIBUTE_NORMAL);
    let uv = float2(mesh, Mesh::ATTRIBUTE_UV_0);
    let light_uv = float2(mesh, Mesh::ATTRIBUTE_UV_1);
    for (name, n) in
        [("normals", normals.map(<[_]>::len)), ("UV_0", uv.map(<[_]>::len)), ("UV_1", light_uv.map(<[_]>::len))]
    {
        if let Some(n) = n {
            if n != pos.len() {
                return Err(MeshError(format!("{n} {name} for {} positions", pos.len())));
            }
        }
    }
    let indices: Vec<u32> = match mesh.try_indices_option().ok().flatten() {
        Some(Indices::U16(i)) => i.iter().map(|&i| i as u32).collect(),
        Some(Indices::U32(i)) => i.clone(),
        None => (0..pos.len() as u32).collect(),
    };
    if !indices.len().is_multiple_of(3) || indices.is_empty() {
        return Err(MeshError(format!("{} indices (a positive multiple of 3 is needed)", indices.len())));
    }
    if let Some(&bad) = indices.iter().find(|&&i| i as usize >= pos.len()) {
        return Err(MeshError(format!("index {bad} past the {} vertices", pos.len())));
    }
    let flip = |t: [f32; 2]| [t[0], 1.0 - t[1]];
    let vertices = (0..pos.len())
        .map(|i| {
            let uv_i = uv.map_or([0.0, 0.0], |u| flip(u[i]));
            let mut v = Vertex::new(pos[i], normals.map_or([0.0, 0.0, 1.0], |n| n[i]), uv_i);
            v.light_uv = light_uv.map_or(uv_i, |l| flip(l[i]));
            v
        })
        .collect();
    let mut out = DMesh { vertices, indices, material_paths: Default::default(), uv_missing: uv.is_none() };
    if normals.is_none() {
        out.compute_normals();
    }
    if let Some(i) =
        out.vertices.iter().position(|v| !v.pos.iter().chain(&v.uv).chain(&v.light_uv).all(|x| x.is_finite()))
    {
        return Err(MeshError(format!("vertex {i} has a NaN or infinite position or UV")));
    }
    out.compute_tangents();
    Ok(out)
}

/// dermis's mesh as a Bevy one, for a skin entity's `Mesh3d`: positions, normals, `UV_0`
/// (the material's UVs, v flipped to Bevy's convention), `UV_1` (the light map's), tangents,
/// and `u32` indices. It keeps its CPU copy (`MAIN_WORLD`), which the plugin reads.
pub fn bevy_mesh(mesh: &DMesh) -> Mesh {
    let v = &mesh.vertices;
    let flip = |t: [f32; 2]| [t[0], 1.0 - t[1]];
    Mesh::new(PrimitiveTopology::TriangleList, RenderAssetUsages::MAIN_WORLD | RenderAssetUsages::RENDER_WORLD)
        .with_inserted_attribute(Mesh::ATTRIBUTE_POSITION, v.iter().map(|v| v.pos).collect::<Vec<_>>())
        .with_inserted_attribute(Mesh::ATTRIBUTE_NORMAL, v.iter().map(|v| v.normal).collect::<Vec<_>>())
        .with_inserted_attribute(Mesh::ATTRIBUTE_UV_0, v.iter().map(|v| flip(v.uv)).collect::<Vec<_>>())
        .with_inserted_attribute(Mesh::ATTRIBUTE_UV_1, v.iter().map(|v| flip(v.light_uv)).collect::<Vec<_>>())
        .with_inserted_attribute(Mesh::ATTRIBUTE_TANGENT, v.iter().map(|v| v.tangent).collect::<Vec<_>>())
        .with_inserted_indices(Indices::U32(mesh.indices.clone()))
}

/// A Bevy light, as the plugin extracts it (world space).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum HostLight {
    /// A `DirectionalLight`: linear colour, illuminance (lux), the direction it shines
    /// along (its transform's forward), whether it casts shadows.
    Directional { color: [f32; 3], lux: f32, forward: BVec3, shadows: bool },
    /// A `SpotLight`: linear colour, intensity (lumens), position, forward, cone half-angles
    /// (radians), shadows.
    Spot { color: [f32; 3], lumens: f32, position: BVec3, forward: BVec3, inner: f32, outer: f32, shadows: bool },
}

/// Bevy's photometric lights as dermis's, in the skin mesh's space (`mesh_from_world` is
/// the inverse of the skin entity's transform).
///
/// - dermis shades `albedo × radiance × cos θ`, Bevy `albedo / π × illuminance × cos θ`: a
///   directional light's radiance is its linear colour × lux / π.
/// - A spot light's lumens / 4π are candela, and Bevy divides by the squared distance; dermis's
///   spots do not fall off with distance, so the falloff is taken once, at the mesh's
///   centre (`centre`, mesh space): radiance = colour × cd / d² / π.
/// - The camera's exposure is not folded in: it is the scene's `exposure`.
/// - Lights past dermis's [`dermis::scene::MAX_LIGHTS`] are dropped (the first ones are kept).
///   Shadows: dermis shadows the first shadow-casting light (its key light) only.
pub fn dermis_lights(lights: &[HostLight], mesh_from_world: Mat4, centre: Vec3) -> Vec<Light> {
    let dir = |d: BVec3| mesh_from_world.transform_vector3(vec3(d)).normalize_or(Vec3::NEG_Y);
    lights
        .iter()
        .take(dermis::scene::MAX_LIGHTS)
        .map(|l| match *l {
            HostLight::Directional { color, lux, forward, shadows } => Light {
                kind: LightKind::Directional { to_light: -dir(forward) },
                radiance: Vec3::from(color) * (lux / PI),
                shadows,
            },
            HostLight::Spot { color, lumens, position, forward, inner, outer, shadows } => {
                let p = mesh_from_world.transform_point3(vec3(position));
                // Bevy's falloff is in world units (metres), so the distance is measured there.
                let world_centre = mesh_from_world.inverse().transform_point3(centre);
                let world_d2 = (world_centre - vec3(position)).length_squared().max(1e-12);
                let cd = lumens / (4.0 * PI);
                Light {
                    kind: LightKind::Spot {
                        position: p,
                        axis: dir(forward),
                        cos_outer: outer.clamp(0.0, PI * 0.5).cos(),
                        cos_inner: inner.clamp(0.0, outer.clamp(0.0, PI * 0.5)).cos(),
                    },
                    radiance: Vec3::from(color) * (cd / world_d2 / PI),
                    shadows,
                }
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_directional_light_keeps_bevy_s_irradiance() {
        let l = [HostLight::Directional { color: [1.0, 0.5, 0.25], lux: PI, forward: BVec3::NEG_Y, shadows: true }];
        let d = dermis_lights(&l, Mat4::IDENTITY, Vec3::ZERO);
        assert_eq!(d.len(), 1);
        assert!((d[0].radiance - Vec3::new(1.0, 0.5, 0.25)).abs().max_element() < 1e-6);
        match d[0].kind {
            LightKind::Directional { to_light } => assert!((to_light - Vec3::Y).length() < 1e-6),
            _ => panic!("directional"),
        }
        // A rotated mesh sees the light from its own side.
        let rot = Mat4::from_rotation_z(std::f32::consts::FRAC_PI_2);
        match dermis_lights(&l, rot.inverse(), Vec3::ZERO)[0].kind {
            LightKind::Directional { to_light } => assert!((to_light - Vec3::X).length() < 1e-5, "{to_light}"),
            _ => panic!("directional"),
        }
    }

    #[test]
    fn a_spot_light_falls_off_at_the_mesh_s_distance() {
        let at = |d: f32| {
            let l = [HostLight::Spot {
                color: [1.0; 3],
                lumens: 4.0 * PI * PI,
                position: BVec3::new(0.0, 0.0, d),
                forward: BVec3::NEG_Z,
                inner: 0.1,
                outer: 0.5,
                shadows: false,
            }];
            dermis_lights(&l, Mat4::IDENTITY, Vec3::ZERO)[0].radiance.x
        };
        assert!((at(1.0) - 1.0).abs() < 1e-5);
        assert!((at(2.0) - 0.25).abs() < 1e-5);
    }

    #[test]
    fn meshes_cross_both_ways() {
        // A bent 8 x 8 grid, its light-map UVs apart from its material UVs.
        let n = 8;
        let mut vertices = vec![];
        for j in 0..=n {
            for i in 0..=n {
                let (u, v) = (i as f32 / n as f32, j as f32 / n as f32);
                let mut vx = Vertex::new([u, v, (u * 3.0).sin() * 0.2], [0.0, 0.0, 1.0], [u, v]);
                vx.light_uv = [0.1 + 0.8 * u, 0.05 + 0.9 * v];
                vertices.push(vx);
            }
        }
        let mut indices = vec![];
        for j in 0..n {
            for i in 0..n {
                let a = j * (n + 1) + i;
                indices.extend([a, a + 1, a + n + 2, a, a + n + 2, a + n + 1]);
            }
        }
        let mut scene = DMesh { vertices, indices, material_paths: Default::default(), uv_missing: false };
        scene.compute_normals();
        scene.compute_tangents();
        let back = dermis_mesh(&bevy_mesh(&scene)).expect("a valid mesh");
        assert_eq!(back.indices, scene.indices);
        let worst = scene
            .vertices
            .iter()
            .zip(&back.vertices)
            .map(|(a, b)| {
                let d = |x: &[f32], y: &[f32]| x.iter().zip(y).map(|(p, q)| (p - q).abs()).fold(0.0, f32::max);
                d(&a.pos, &b.pos).max(d(&a.uv, &b.uv)).max(d(&a.light_uv, &b.light_uv)).max(d(&a.tangent, &b.tangent))
            })
            .fold(0.0, f32::max);
        assert!(worst < 1e-6, "largest difference {worst}");
    }
}
