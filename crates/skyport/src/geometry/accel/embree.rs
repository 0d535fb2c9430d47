//! Intel Embree 3 backend (cargo feature `embree`; needs the system library, on Debian
//! `apt-get install libembree-dev`).
//!
//! It uses the `embree` crate only for its raw bindings (`embree::sys`) and its link line.
//! The crate's safe wrapper cannot express what we need: it has no filter callbacks, and its
//! `Scene::commit(&'a self)` borrows the scene for the committed scene's whole lifetime, which
//! would make [`EmbreeAccel`] self-referential. With the C API, [`EmbreeAccel`] simply owns
//! one reference to an `RTCDevice` and one to an `RTCScene` and releases both in `Drop`; the
//! geometries and their vertex/index buffers are owned by Embree (the scene holds the only
//! reference to each geometry, the geometry to its buffers), so nothing borrows and nothing
//! leaks.
//!
//! Layout: geometry 0 holds the opaque triangles, geometry 1 the masked (alpha-tested) ones.
//! Only geometry 1 has intersection and occlusion filter callbacks, so opaque hits cost
//! nothing extra. The callback reads the query's [`HitFilter`] from the intersect context,
//! which we extend with our own fields (the Embree 3 way of passing per-query data). A
//! rejected candidate is simply not a hit: Embree keeps traversing, so the ray continues to
//! the triangles behind it, exactly as in the obvhs backend.
//!
//! Conventions: Embree's `(u, v)` are the weights of vertices 1 and 2, the same as our
//! `(b1, b2)`; its `primID` indexes the geometry's triangles, mapped back to soup indices
//! through `ids`. Embree accepts hits with `tnear < t <= tfar`; we pass `tnear = 0` and the
//! float just below `t_max` as `tfar`, giving our open range (0, t_max).

use std::any::Any;
use std::cell::Cell;
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::ptr;
use std::time::{Duration, Instant};

use embree::sys::*;
use glam::Vec3;

use super::{Accel, AccelError, HitFilter, TriangleHit};
use crate::geometry::Ray;

const INVALID_ID: u32 = u32::MAX;
const OPAQUE_GEOMETRY: u32 = 0;
const MASKED_GEOMETRY: u32 = 1;

/// Embree 3 BVH over the triangle soup.
pub struct EmbreeAccel {
    device: RTCDevice,
    scene: RTCScene,
    /// Soup index of each triangle of geometry 0 (opaque) and 1 (masked).
    ids: [Vec<u32>; 2],
    robust: bool,
    build_time: Duration,
}

// SAFETY: after `rtcCommitScene` the scene is immutable, and Embree documents ray queries on a
// committed scene as safe from any number of threads at once. The handles are only released in
// `Drop`, which has exclusive access. `ids` is plain owned data.
unsafe impl Send for EmbreeAccel {}
unsafe impl Sync for EmbreeAccel {}

/// Our intersect context: Embree's context first, so that a pointer to it is a pointer to
/// the whole struct (`repr(C)`), then what the filter callback needs.
#[repr(C)]
struct FilterContext<'a> {
    ctx: RTCIntersectContext,
    filter: HitFilter<'a>,
    masked_ids: &'a [u32],
    /// A panic raised by `filter`, re-raised once Embree has returned (unwinding through C
    /// frames is not allowed).
    panic: Cell<Option<Box<dyn Any + Send>>>,
}

impl<'a> FilterContext<'a> {
    fn new(filter: HitFilter<'a>, masked_ids: &'a [u32]) -> Self {
        Self {
            ctx: RTCIntersectContext { flags: RTCIntersectContextFlags::INCOHERENT, filter: None, instID: [INVALID_ID; 1] },
            filter,
            masked_ids,
            panic: Cell::new(None),
        }
    }

    fn resume_panic(self) {
        if let Some(p) = self.panic.into_inner() {
            resume_unwind(p);
        }
    }
}

/// Filter callback of the masked geometry, for both closest-hit and occlusion queries.
///
/// # Safety
/// Called by Embree only, with `args.context` pointing at the `ctx` field of a live
/// [`FilterContext`] (every query of [`EmbreeAccel`] passes one) and `ray`/`hit` pointing at
/// `N` rays and hits in Embree's SOA layout (`rtcore_ray.h`: `tfar` at float `8N + i`; `u`,
/// `v`, `primID` at words `3N + i`, `4N + i`, `5N + i` of the hit).
unsafe extern "C" fn masked_filter(args: *const RTCFilterFunctionNArguments) {
    let args = &*args;
    let fc = &*(args.context as *const FilterContext<'_>);
    let n = args.N as usize;
    let ray = args.ray as *const f32;
    let hit_f = args.hit as *const f32;
    let hit_u = args.hit as *const u32;
    for i in 0..n {
        let valid = args.valid.add(i);
        if *valid == 0 {
            continue;
        }
        let prim = *hit_u.add(5 * n + i);
        let hit = TriangleHit {
            prim: fc.masked_ids[prim as usize],
            t: *ray.add(8 * n + i),
            b1: *hit_f.add(3 * n + i),
            b2: *hit_f.add(4 * n + i),
        };
        let accept = match fc.panic.take() {
            Some(p) => {
                fc.panic.set(Some(p));
                false
            }
            None => catch_unwind(AssertUnwindSafe(|| (fc.filter)(&hit))).unwrap_or_else(|p| {
                fc.panic.set(Some(p));
                false
            }),
        };
        if !accept {
            *valid = 0;
        }
    }
}

/// The largest float below `t` (for positive finite `t`; infinity stays infinity).
#[inline]
fn below(t: f32) -> f32 {
    if t.is_finite() {
        f32::from_bits(t.to_bits() - 1)
    } else {
        t
    }
}

#[inline]
fn rtc_ray(ray: &Ray, t_max: f32) -> RTCRay {
    RTCRay {
        org_x: ray.o.x,
        org_y: ray.o.y,
        org_z: ray.o.z,
        tnear: 0.0,
        dir_x: ray.d.x,
        dir_y: ray.d.y,
        dir_z: ray.d.z,
        time: 0.0,
        tfar: below(t_max),
        mask: u32::MAX,
        id: 0,
        flags: 0,
    }
}

impl EmbreeAccel {
    /// Builds with Embree's robust (watertight) mode, the default: no ray slips through a
    /// shared edge, like our own triangle test.
    pub fn new(triangles: &[[Vec3; 3]], masked: &[bool]) -> Result<Self, AccelError> {
        Self::with_options(triangles, masked, true)
    }

    /// Builds with `RTC_SCENE_FLAG_ROBUST` on or off and `RTC_BUILD_QUALITY_MEDIUM`.
    pub fn with_options(triangles: &[[Vec3; 3]], masked: &[bool], robust: bool) -> Result<Self, AccelError> {
        let start = Instant::now();
        let mut ids: [Vec<u32>; 2] = [Vec::new(), Vec::new()];
        for i in 0..triangles.len() {
            let m = masked.get(i).copied().unwrap_or(false);
            ids[m as usize].push(i as u32);
        }
        // SAFETY: plain C API use. Every handle created here is either released below or
        // owned by the returned value (released in `Drop`), also on the error paths.
        unsafe {
            let device = rtcNewDevice(ptr::null());
            if device.is_null() {
                return Err(AccelError::Embree(format!("rtcNewDevice failed ({:?})", rtcGetDeviceError(ptr::null_mut()))));
            }
            let scene = rtcNewScene(device);
            // From here on `accel`'s Drop releases scene and device on every exit.
            let mut accel = EmbreeAccel { device, scene, ids, robust, build_time: Duration::ZERO };
            if scene.is_null() {
                return Err(AccelError::Embree(format!("rtcNewScene failed ({:?})", rtcGetDeviceError(device))));
            }
            let flags = if robust { RTCSceneFlags::ROBUST } else { RTCSceneFlags::NONE };
            rtcSetSceneFlags(scene, flags);
            rtcSetSceneBuildQuality(scene, RTCBuildQuality::MEDIUM);
            for (geom_id, list) in [(OPAQUE_GEOMETRY, &accel.ids[0]), (MASKED_GEOMETRY, &accel.ids[1])] {
                if list.is_empty() {
                    continue;
                }
                accel.attach_triangles(geom_id, list, triangles)?;
            }
            rtcCommitScene(scene);
            match rtcGetDeviceError(device) {
                RTCError::NONE => {}
                e => return Err(AccelError::Embree(format!("building the scene failed ({e:?})"))),
            }
            accel.build_time = start.elapsed();
            Ok(accel)
        }
    }

    /// Creates, fills and attaches one triangle geometry with id `geom_id`.
    ///
    /// # Safety
    /// `self.device` and `self.scene` must be valid and the scene not yet committed.
    unsafe fn attach_triangles(&self, geom_id: u32, list: &[u32], triangles: &[[Vec3; 3]]) -> Result<(), AccelError> {
        let geom = rtcNewGeometry(self.device, RTCGeometryType::TRIANGLE);
        if geom.is_null() {
            return Err(AccelError::Embree(format!("rtcNewGeometry failed ({:?})", rtcGetDeviceError(self.device))));
        }
        let n = list.len();
        // Embree allocates (and pads for its 16-byte loads) buffers made this way and frees
        // them with the geometry.
        let verts = rtcSetNewGeometryBuffer(geom, RTCBufferType::VERTEX, 0, RTCFormat::FLOAT3, 12, 3 * n) as *mut [f32; 3];
        let index = rtcSetNewGeometryBuffer(geom, RTCBufferType::INDEX, 0, RTCFormat::UINT3, 12, n) as *mut [u32; 3];
        if verts.is_null() || index.is_null() {
            rtcReleaseGeometry(geom);
            return Err(AccelError::Embree(format!("buffer allocation failed ({:?})", rtcGetDeviceError(self.device))));
        }
        let verts = std::slice::from_raw_parts_mut(verts, 3 * n);
        let index = std::slice::from_raw_parts_mut(index, n);
        for (k, &i) in list.iter().enumerate() {
            let t = &triangles[i as usize];
            for j in 0..3 {
                verts[3 * k + j] = t[j].to_array();
            }
            let b = 3 * k as u32;
            index[k] = [b, b + 1, b + 2];
        }
        if geom_id == MASKED_GEOMETRY {
            rtcSetGeometryIntersectFilterFunction(geom, Some(masked_filter));
            rtcSetGeometryOccludedFilterFunction(geom, Some(masked_filter));
        }
        rtcCommitGeometry(geom);
        rtcAttachGeometryByID(self.scene, geom, geom_id);
        // The scene now holds its own reference.
        rtcReleaseGeometry(geom);
        match rtcGetDeviceError(self.device) {
            RTCError::NONE => Ok(()),
            e => Err(AccelError::Embree(format!("creating geometry {geom_id} failed ({e:?})"))),
        }
    }

    /// The Embree library's version, e.g. `3.13.5`.
    pub fn library_version(&self) -> String {
        // SAFETY: valid device.
        let v = unsafe { rtcGetDeviceProperty(self.device, RTCDeviceProperty::VERSION) };
        format!("{}.{}.{}", v / 10000, v / 100 % 100, v % 100)
    }

    /// Whether the scene was built with `RTC_SCENE_FLAG_ROBUST`.
    pub fn robust(&self) -> bool {
        self.robust
    }
}

impl Drop for EmbreeAccel {
    fn drop(&mut self) {
        // SAFETY: we own one reference to each handle; the scene releases its geometries.
        unsafe {
            if !self.scene.is_null() {
                rtcReleaseScene(self.scene);
            }
            rtcReleaseDevice(self.device);
        }
    }
}

impl Accel for EmbreeAccel {
    fn name(&self) -> &'static str {
        if self.robust {
            "embree3"
        } else {
            "embree3-fast"
        }
    }

    fn intersect(&self, ray: &Ray, t_max: f32, filter: HitFilter<'_>) -> Option<TriangleHit> {
        // Also rejects NaN.
        if t_max.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return None;
        }
        let mut fc = FilterContext::new(filter, &self.ids[1]);
        let mut rh = RTCRayHit {
            ray: rtc_ray(ray, t_max),
            hit: RTCHit { Ng_x: 0.0, Ng_y: 0.0, Ng_z: 0.0, u: 0.0, v: 0.0, primID: INVALID_ID, geomID: INVALID_ID, instID: [INVALID_ID; 1] },
        };
        // SAFETY: committed scene; `fc` outlives the call and starts with the Embree context.
        unsafe { rtcIntersect1(self.scene, &mut fc.ctx, &mut rh) };
        fc.resume_panic();
        let geom = rh.hit.geomID;
        if geom == INVALID_ID {
            return None;
        }
        Some(TriangleHit { prim: self.ids[geom as usize][rh.hit.primID as usize], t: rh.ray.tfar, b1: rh.hit.u, b2: rh.hit.v })
    }

    fn occluded(&self, ray: &Ray, t_max: f32, filter: HitFilter<'_>) -> bool {
        if t_max.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater) {
            return false;
        }
        let mut fc = FilterContext::new(filter, &self.ids[1]);
        let mut r = rtc_ray(ray, t_max);
        // SAFETY: as in `intersect`.
        unsafe { rtcOccluded1(self.scene, &mut fc.ctx, &mut r) };
        fc.resume_panic();
        // Embree marks an occluded ray by setting tfar to -inf.
        r.tfar == f32::NEG_INFINITY
    }

    fn build_time(&self) -> Duration {
        self.build_time
    }
}
