//! Constraint surfaces (paper eqs. 5–7, 14), known to the controller (assumption 3).
//!
//! Each surface bounds an environment region. At a tip position `p` it gives the signed
//! penetration `d` (positive inside the environment), the unit normal `n` pointing out of the
//! environment, and the constraint Jacobian `J_t = (n_x, n_y, 0)` (eq. 7 normalised; the
//! paper's flat `J_t = [−0.5, −1, 0]` is this `n` unnormalised). A contact force on the tip
//! is `F_t = λ_t·J_tᵀ` (eq. 14) with `λ_t > 0` when the environment pushes.

use nalgebra::{RealField, Vector2, Vector3};

/// A known environment the tip may touch.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Surface<T: RealField + Copy> {
    /// Free space: no constraint, no contact-force loop.
    None,
    /// A half-plane environment bounded by a line through `point` (m), with unit outward
    /// normal `normal`: the environment is `{p : normal·(p − point) < 0}`.
    Flat {
        /// Any point of the boundary line, m.
        point: Vector2<T>,
        /// Unit normal pointing out of the environment.
        normal: Vector2<T>,
    },
    /// A disc environment (a cylinder seen end-on) of `radius` m about `centre`: the tip
    /// works on its outside, the normal points away from the centre.
    Disc {
        /// Disc centre, m.
        centre: Vector2<T>,
        /// Disc radius, m (0.4 in scenario S3).
        radius: T,
    },
}

/// Geometry of a surface at one tip position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint<T: RealField + Copy> {
    /// Penetration `d` into the environment, m (negative: outside, distance to the surface).
    pub penetration_m: T,
    /// Unit normal `n` pointing out of the environment.
    pub normal: Vector2<T>,
}

impl<T: RealField + Copy> Surface<T> {
    /// The flat surface of scenario S2 rotated freely: a line given by `a·x + b·y = c` with the
    /// environment on the side `a·x + b·y > c`. Returns `None` when `(a, b)` is zero, any
    /// input is not finite, or the line lies too far away to be represented.
    ///
    /// The coefficients are first divided by `max(|a|, |b|)`, so `|(a, b)|²` can neither
    /// overflow nor underflow whatever their scale.
    pub fn flat_from_line(a: T, b: T, c: T) -> Option<Self> {
        if !(a.is_finite() && b.is_finite() && c.is_finite()) {
            return None;
        }
        let scale = a.abs().max(b.abs());
        if !(scale > T::zero()) {
            return None;
        }
        let g = Vector2::new(a / scale, b / scale);
        let c = c / scale;
        // |g| ∈ [1, √2].
        let norm = g.norm();
        let normal = -g / norm;
        let point = g * (c / (norm * norm));
        let surface = Surface::Flat { point, normal };
        surface.is_valid().then_some(surface)
    }

    /// `true` for [`Surface::None`].
    pub fn is_free_space(&self) -> bool {
        matches!(self, Surface::None)
    }

    /// `true` when every parameter is finite, normals are unit (to 1e-3) and radii positive.
    pub fn is_valid(&self) -> bool {
        let tol = T::from_subset(&1e-3);
        match self {
            Surface::None => true,
            Surface::Flat { point, normal } => {
                point.as_slice().iter().all(|v| v.is_finite())
                    && normal.as_slice().iter().all(|v| v.is_finite())
                    && (normal.norm() - T::one()).abs() <= tol
            }
            Surface::Disc { centre, radius } => {
                centre.as_slice().iter().all(|v| v.is_finite())
                    && radius.is_finite()
                    && *radius > T::zero()
            }
        }
    }

    /// Penetration and normal at tip position `p` (m). `None` in free space, or at the centre
    /// of a disc where the normal is undefined.
    pub fn at(&self, p: &Vector2<T>) -> Option<SurfacePoint<T>> {
        match self {
            Surface::None => None,
            Surface::Flat { point, normal } => Some(SurfacePoint {
                penetration_m: -normal.dot(&(p - point)),
                normal: *normal,
            }),
            Surface::Disc { centre, radius } => {
                let r = p - centre;
                let dist = r.norm();
                if dist <= T::default_epsilon() {
                    return None;
                }
                Some(SurfacePoint {
                    penetration_m: *radius - dist,
                    normal: r / dist,
                })
            }
        }
    }

    /// Constraint Jacobian `J_t = (n_x, n_y, 0)` at `p` (eq. 7), zero in free space.
    pub fn j_t(&self, p: &Vector2<T>) -> Vector3<T> {
        match self.at(p) {
            Some(sp) => Vector3::new(sp.normal.x, sp.normal.y, T::zero()),
            None => Vector3::zeros(),
        }
    }
}
