//! The Foxglove 3D scene of a sample, from the `foxglove` crate's typed messages
//! (`foxglove.SceneUpdate`, protobuf-encoded, its schema shipped by the crate): entity `robot`
//! (both arms, the object triangle grasp 1 – grasp 2 – tip, tip, desired tip, true and RLS
//! COM) per sample, entity `environment` (the surface) once. Coordinates are the world plane
//! (frame [`SCENE_FRAME`], z = 0), m. A primitive with a non-finite point is left out.

use foxglove::Encode;
use foxglove::messages::{
    Color, LinePrimitive, Point3, Pose, Quaternion, SceneEntity, SceneUpdate, SpherePrimitive,
    Timestamp, Vector3, line_primitive,
};

use super::McapTraceError;
use crate::trace::Sample;
use ahpf_core::surface::Surface;

/// Frame of every scene entity (the world plane, z = 0).
pub const SCENE_FRAME: &str = "world";

/// RGBA in `[0, 1]`.
type Rgba = [f64; 4];
const ARM1: Rgba = [0.12, 0.47, 0.71, 1.0];
const ARM2: Rgba = [1.0, 0.5, 0.05, 1.0];
const OBJECT: Rgba = [0.17, 0.63, 0.17, 1.0];
const JOINT: Rgba = [0.2, 0.2, 0.2, 1.0];
const TIP: Rgba = [0.84, 0.15, 0.16, 1.0];
const TIP_DESIRED: Rgba = [0.95, 0.85, 0.1, 0.8];
const COM_TRUE: Rgba = [0.0, 0.0, 0.0, 1.0];
const COM_RLS: Rgba = [0.58, 0.4, 0.74, 0.9];
const SURFACE: Rgba = [0.5, 0.5, 0.5, 1.0];
const SURFACE_INSIDE: Rgba = [0.5, 0.5, 0.5, 0.4];

fn color(c: Rgba) -> Option<Color> {
    Some(Color {
        r: c[0],
        g: c[1],
        b: c[2],
        a: c[3],
    })
}

fn finite(p: [f64; 2]) -> bool {
    p[0].is_finite() && p[1].is_finite()
}

fn identity_at(p: [f64; 2]) -> Option<Pose> {
    Some(Pose {
        position: Some(Vector3 {
            x: p[0],
            y: p[1],
            z: 0.0,
        }),
        orientation: Some(Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        }),
    })
}

/// A line through `points` (thickness in m); `None` if a point is not finite.
fn line(
    kind: line_primitive::Type,
    thickness_m: f64,
    points: &[[f64; 2]],
    c: Rgba,
) -> Option<LinePrimitive> {
    points.iter().all(|p| finite(*p)).then(|| LinePrimitive {
        r#type: kind as i32,
        pose: identity_at([0.0, 0.0]),
        thickness: thickness_m,
        scale_invariant: false,
        points: points
            .iter()
            .map(|p| Point3 {
                x: p[0],
                y: p[1],
                z: 0.0,
            })
            .collect(),
        color: color(c),
        colors: Vec::new(),
        indices: Vec::new(),
    })
}

/// A sphere of diameter `d` (m) at `p`; `None` if `p` is not finite.
fn sphere(p: [f64; 2], d: f64, c: Rgba) -> Option<SpherePrimitive> {
    finite(p).then(|| SpherePrimitive {
        pose: identity_at(p),
        size: Some(Vector3 { x: d, y: d, z: d }),
        color: color(c),
    })
}

/// MCAP time (ns) as a Foxglove timestamp (saturating past 2106).
fn timestamp(t_ns: u64) -> Timestamp {
    let sec = u32::try_from(t_ns / 1_000_000_000).unwrap_or(u32::MAX);
    Timestamp::new_checked(sec, (t_ns % 1_000_000_000) as u32).unwrap_or(Timestamp::MAX)
}

fn entity(
    id: &str,
    t_ns: u64,
    spheres: Vec<SpherePrimitive>,
    lines: Vec<LinePrimitive>,
) -> SceneUpdate {
    SceneUpdate {
        deletions: Vec::new(),
        entities: vec![SceneEntity {
            timestamp: Some(timestamp(t_ns)),
            frame_id: SCENE_FRAME.to_string(),
            id: id.to_string(),
            spheres,
            lines,
            ..SceneEntity::default()
        }],
    }
}

/// The scene of one sample: entity `robot`.
pub fn robot_scene(s: &Sample, t_ns: u64) -> SceneUpdate {
    use line_primitive::Type::{LineLoop, LineStrip};
    let j = &s.joints_xy;
    let tip = [s.x_t[0], s.x_t[1]];
    let lines = [
        line(LineStrip, 0.012, &j[0..4], ARM1),
        line(LineStrip, 0.012, &j[4..8], ARM2),
        line(LineLoop, 0.008, &[j[3], j[7], tip], OBJECT),
    ];
    let spheres = j.iter().map(|p| sphere(*p, 0.025, JOINT)).chain([
        sphere(tip, 0.018, TIP),
        sphere([s.x_td[0], s.x_td[1]], 0.014, TIP_DESIRED),
        sphere(s.com_true, 0.016, COM_TRUE),
        sphere(s.com_rls, 0.012, COM_RLS),
    ]);
    entity(
        "robot",
        t_ns,
        spheres.flatten().collect(),
        lines.into_iter().flatten().collect(),
    )
}

/// The surface: entity `environment` (no primitives in free space). A flat surface is drawn
/// 1.2 m long with a lighter parallel line 2 cm inside it (the solid side); a disc as a
/// 96-gon.
pub fn environment_scene(env: Surface<f64>, t_ns: u64) -> SceneUpdate {
    use line_primitive::Type::{LineLoop, LineStrip};
    let lines = match env {
        Surface::None => Vec::new(),
        Surface::Flat { point, normal } => {
            let t = [-normal[1], normal[0]];
            let half = 0.6;
            let seg = |off: f64| {
                let o = [point[0] - off * normal[0], point[1] - off * normal[1]];
                [
                    [o[0] - half * t[0], o[1] - half * t[1]],
                    [o[0] + half * t[0], o[1] + half * t[1]],
                ]
            };
            [
                line(LineStrip, 0.006, &seg(0.0), SURFACE),
                line(LineStrip, 0.003, &seg(0.02), SURFACE_INSIDE),
            ]
            .into_iter()
            .flatten()
            .collect()
        }
        Surface::Disc { centre, radius } => {
            let n = 96;
            let pts: Vec<[f64; 2]> = (0..n)
                .map(|k| {
                    let a = 2.0 * std::f64::consts::PI * f64::from(k) / f64::from(n);
                    [centre[0] + radius * a.cos(), centre[1] + radius * a.sin()]
                })
                .collect();
            line(LineLoop, 0.006, &pts, SURFACE).into_iter().collect()
        }
    };
    entity("environment", t_ns, Vec::new(), lines)
}

/// Encodes a scene (protobuf) into `buf`, replacing its contents.
pub fn encode(update: &SceneUpdate, buf: &mut Vec<u8>) -> Result<(), McapTraceError> {
    buf.clear();
    update
        .encode(buf)
        .map_err(|e| McapTraceError::Format(format!("scene encoding failed: {e}")))
}

/// The scene channel's schema (`foxglove.SceneUpdate`, `protobuf`, the file descriptor set)
/// as the foxglove crate ships it.
pub fn schema() -> foxglove::Schema {
    SceneUpdate::get_schema()
        .unwrap_or_else(|| foxglove::Schema::new("foxglove.SceneUpdate", "protobuf", Vec::new()))
}

/// The scene's message encoding (`protobuf`).
pub fn message_encoding() -> String {
    SceneUpdate::get_message_encoding()
}

#[cfg(test)]
mod tests {
    use super::*;
    use foxglove::Decode;

    #[test]
    fn the_robot_scene_decodes_and_drops_non_finite_primitives() {
        let mut s = Sample::default();
        for (k, p) in s.joints_xy.iter_mut().enumerate() {
            *p = [k as f64 * 0.1, 0.5];
        }
        s.x_t = [0.3, 0.9, 0.0];
        s.com_rls = [f64::NAN, 0.0];
        let mut buf = Vec::new();
        encode(&robot_scene(&s, 1_500_000_000), &mut buf).unwrap();
        let back = SceneUpdate::decode(&buf[..]).unwrap();
        let e = &back.entities[0];
        assert_eq!((e.id.as_str(), e.frame_id.as_str()), ("robot", SCENE_FRAME));
        let ts = e.timestamp.unwrap();
        assert_eq!((ts.sec(), ts.nsec()), (1, 500_000_000));
        assert_eq!(e.lines.len(), 3);
        assert_eq!(e.lines[2].points[2].y, 0.9);
        assert_eq!(e.spheres.len(), 8 + 3, "the NaN RLS COM is left out");
        assert_eq!(schema().name, "foxglove.SceneUpdate");
        assert_eq!(schema().encoding, "protobuf");
    }

    #[test]
    fn the_environment_scene_draws_each_surface() {
        let count = |env| environment_scene(env, 0).entities[0].lines.len();
        assert_eq!(count(Surface::None), 0);
        let flat = Surface::Flat {
            point: nalgebra::Vector2::new(0.0, 1.0),
            normal: nalgebra::Vector2::new(0.0, -1.0),
        };
        assert_eq!(count(flat), 2);
        let disc = environment_scene(
            Surface::Disc {
                centre: nalgebra::Vector2::new(0.0, 1.0),
                radius: 0.2,
            },
            0,
        );
        assert_eq!(disc.entities[0].lines[0].points.len(), 96);
    }
}
