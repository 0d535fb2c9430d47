//! Orthonormal shading frames.

use glam::Vec3;

/// Right-handed orthonormal basis `(s, t, n)` with `s × t = n`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Frame {
    /// First tangent.
    pub s: Vec3,
    /// Second tangent.
    pub t: Vec3,
    /// Normal (the local +z axis).
    pub n: Vec3,
}

impl Frame {
    /// Builds a frame around a unit normal without branches on the normal's direction
    /// (Duff et al. 2017, "Building an Orthonormal Basis, Revisited", Listing 3).
    /// A non-unit `n` gives a non-orthonormal result; it never panics.
    #[inline]
    pub fn from_normal(n: Vec3) -> Self {
        let sign = 1.0f32.copysign(n.z);
        let a = -1.0 / (sign + n.z);
        let b = n.x * n.y * a;
        Self {
            s: Vec3::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
            t: Vec3::new(b, sign + n.y * n.y * a, -n.y),
            n,
        }
    }

    /// World vector → coordinates in this frame (`z` along `n`).
    #[inline]
    pub fn to_local(&self, v: Vec3) -> Vec3 {
        Vec3::new(v.dot(self.s), v.dot(self.t), v.dot(self.n))
    }

    /// Coordinates in this frame → world vector.
    #[inline]
    pub fn to_world(&self, v: Vec3) -> Vec3 {
        self.s * v.x + self.t * v.y + self.n * v.z
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{warp::sample_uniform_sphere, Pcg32};

    fn check(n: Vec3) {
        let f = Frame::from_normal(n);
        for (a, b) in [(f.s, f.t), (f.t, f.n), (f.n, f.s)] {
            assert!(a.dot(b).abs() < 1e-6, "{n:?}: {f:?}");
        }
        for v in [f.s, f.t] {
            assert!((v.length() - 1.0).abs() < 1e-6, "{n:?}: {f:?}");
        }
        assert!(
            (f.s.cross(f.t) - n).length() < 1e-5,
            "not right-handed: {f:?}"
        );
        let v = Vec3::new(0.3, -0.5, 0.8);
        assert!((f.to_world(f.to_local(v)) - v).length() < 1e-6);
    }

    #[test]
    fn orthonormal_for_random_and_special_normals() {
        let mut rng = Pcg32::new(3, 0);
        for _ in 0..10_000 {
            check(sample_uniform_sphere(rng.next_vec2()));
        }
        for n in [
            Vec3::Z,
            -Vec3::Z,
            Vec3::X,
            -Vec3::Y,
            Vec3::new(1e-4, 0.0, -1.0).normalize(),
        ] {
            check(n);
        }
        check(Vec3::new(1.0, 0.0, -0.0));
    }
}
