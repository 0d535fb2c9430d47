//! pbrt-v4 environment images: equal-area octahedral squares (Clarberg 2008, "Fast
//! Equal-Area Mapping of the (Hemi)Sphere using SIMD"; pbrt-v4 book, section 3.8.3), resampled
//! into the latitude-longitude images the dome uses.

use std::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI};

use glam::{Mat3, Vec2, Vec3};
use rayon::prelude::*;

use skyport::lights::dome::EnvMap;
use skyport::materials::Bitmap;
use skyport::spectrum::luminance;
use skyport::Rgb;

/// pbrt-v4 `EqualAreaSquareToSphere`: a point of \[0,1\]^2 to a unit direction (+z at the centre
/// of the square, -z at its corners).
pub fn equal_area_square_to_sphere(p: Vec2) -> Vec3 {
    let (u, v) = (2.0 * p.x - 1.0, 2.0 * p.y - 1.0);
    let (up, vp) = (u.abs(), v.abs());
    let signed_distance = 1.0 - (up + vp);
    let r = 1.0 - signed_distance.abs();
    let phi = if r == 0.0 { 1.0 } else { (vp - up) / r + 1.0 } * FRAC_PI_4;
    let z = (1.0 - r * r).copysign(signed_distance);
    let cos_phi = phi.cos().copysign(u);
    let sin_phi = phi.sin().copysign(v);
    let s = r * (2.0 - r * r).max(0.0).sqrt();
    Vec3::new(cos_phi * s, sin_phi * s, z)
}

/// pbrt-v4 `EqualAreaSphereToSquare`, the inverse of [`equal_area_square_to_sphere`] (with an
/// exact arctangent where pbrt uses a polynomial fit of it).
pub fn equal_area_sphere_to_square(d: Vec3) -> Vec2 {
    let (x, y, z) = (d.x.abs(), d.y.abs(), d.z.abs());
    let r = (1.0 - z).max(0.0).sqrt();
    let a = x.max(y);
    let b = if a == 0.0 { 0.0 } else { x.min(y) / a };
    let mut phi = b.atan() / FRAC_PI_2;
    if x < y {
        phi = 1.0 - phi;
    }
    let mut v = phi * r;
    let mut u = r - v;
    if d.z < 0.0 {
        std::mem::swap(&mut u, &mut v);
        u = 1.0 - u;
        v = 1.0 - v;
    }
    Vec2::new(0.5 * (u.copysign(d.x) + 1.0), 0.5 * (v.copysign(d.y) + 1.0))
}

/// pbrt-v4 `Image::LookupNearest` with `WrapMode::OctahedralSphere` (image row 0 at v = 0).
fn lookup_nearest(image: &Bitmap, st: Vec2) -> Rgb {
    let n = image.width() as i64;
    let (mut x, mut y) = ((st.x * n as f32) as i64, (st.y * n as f32) as i64);
    if x < 0 {
        x = -x - 1;
        y = n - 1 - y;
    } else if x >= n {
        x = 2 * n - 1 - x;
        y = n - 1 - y;
    }
    if y < 0 {
        x = n - 1 - x;
        y = -y - 1;
    } else if y >= n {
        x = n - 1 - x;
        y = 2 * n - 1 - y;
    }
    image.texel(x.clamp(0, n - 1), y.clamp(0, n - 1))
}

/// Resamples a square equal-area map into a 2N x N latitude-longitude image in the dome's
/// convention ([`EnvMap::uv_to_direction`], map space = world space).
///
/// `light_to_world` is the infinite light's transform: a world direction `w` sees pbrt's
/// radiance at `EqualAreaSphereToSquare(normalize(light_to_world^-1 w))` (pbrt-v4
/// `ImageInfiniteLight::Le`). pbrt looks texels up without interpolation, so each target texel
/// averages 3 x 3 nearest lookups over its extent, which keeps the radiance integral.
pub fn equal_area_to_lat_long(image: &Bitmap, light_to_world: Mat3) -> Bitmap {
    let n = image.width().max(1);
    let (w, h) = (2 * n, n);
    let world_to_light = light_to_world.inverse();
    const SUB: u32 = 3;
    let rows: Vec<Vec<Rgb>> = (0..h)
        .into_par_iter()
        .map(|y| {
            (0..w)
                .map(|x| {
                    let mut sum = Rgb::ZERO;
                    for j in 0..SUB {
                        for i in 0..SUB {
                            let uv = Vec2::new(
                                (x as f32 + (i as f32 + 0.5) / SUB as f32) / w as f32,
                                (y as f32 + (j as f32 + 0.5) / SUB as f32) / h as f32,
                            );
                            let d = (world_to_light * EnvMap::uv_to_direction(uv)).normalize_or_zero();
                            sum += lookup_nearest(image, equal_area_sphere_to_square(d)).max(Rgb::ZERO);
                        }
                    }
                    sum / (SUB * SUB) as f32
                })
                .collect()
        })
        .collect();
    Bitmap::new(w, h, rows.into_iter().flatten().collect())
}

/// The illuminance scale of pbrt-v4's `"float illuminance"` for an image infinite light
/// (`Light::Create`, "infinite"): the sum over texels of the upper (+z) hemisphere of
/// luminance x cos(theta), times 2 pi / texel count, exactly as pbrt-v4 computes it.
pub fn pbrt_upper_hemisphere_illuminance(image: &Bitmap) -> f32 {
    let (w, h) = (image.width(), image.height());
    let mut sum = 0.0f64;
    for y in 0..h {
        for x in 0..w {
            let d = equal_area_square_to_sphere(Vec2::new((x as f32 + 0.5) / w as f32, (y as f32 + 0.5) / h as f32));
            if d.z > 0.0 {
                sum += (luminance(image.get((y * w + x) as usize)) * d.z) as f64;
            }
        }
    }
    (sum * 2.0 * PI as f64 / (w as f64 * h as f64)) as f32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mappings_are_inverse() {
        for j in 0..37 {
            for i in 0..37 {
                let p = Vec2::new((i as f32 + 0.3) / 37.0, (j as f32 + 0.6) / 37.0);
                let d = equal_area_square_to_sphere(p);
                assert!((d.length() - 1.0).abs() < 1e-5, "{p} -> {d}");
                let q = equal_area_sphere_to_square(d);
                assert!((p - q).length() < 1e-4, "{p} -> {d} -> {q}");
            }
        }
        assert!((equal_area_square_to_sphere(Vec2::splat(0.5)) - Vec3::Z).length() < 1e-6);
        assert!((equal_area_square_to_sphere(Vec2::ZERO) + Vec3::Z).length() < 1e-6);
    }

    #[test]
    fn resampling_keeps_the_radiance_integral() {
        // A map bright in the +z hemisphere only: the lat-long integral over the sphere must match.
        let n = 32;
        let texels = (0..n * n)
            .map(|i| {
                let (x, y) = (i % n, i / n);
                let d = equal_area_square_to_sphere(Vec2::new((x as f32 + 0.5) / n as f32, (y as f32 + 0.5) / n as f32));
                Rgb::splat(if d.z > 0.0 { 2.0 } else { 0.0 })
            })
            .collect();
        let map = Bitmap::new(n, n, texels);
        let ll = equal_area_to_lat_long(&map, Mat3::IDENTITY);
        let mut integral = 0.0;
        for y in 0..ll.height() {
            let sin = ((y as f32 + 0.5) / ll.height() as f32 * PI).sin();
            for x in 0..ll.width() {
                integral += ll.get((y * ll.width() + x) as usize).x * sin;
            }
        }
        integral *= 2.0 * PI * PI / (ll.width() * ll.height()) as f32;
        // Each equal-area texel covers 4 pi / n^2 steradians.
        let expected: f32 = map.texels().map(|t| t.x).sum::<f32>() * 4.0 * PI / (n * n) as f32;
        assert!((integral - expected).abs() < 0.01 * expected, "{integral} vs {expected}");
    }
}
