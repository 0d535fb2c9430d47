//! Integrator, sensor (`perspective`), film (`hdrfilm`), reconstruction filter and sampler.

use glam::Mat4;

use super::values::Props;
use super::xml::Elem;
use super::Builder;
use skyport::description::{CameraDesc, CropWindow, FilmDesc, FilterDesc, FovAxis, IntegratorDesc};
use skyport::sampler::SamplerKind;
use skyport::SceneError;

/// Largest accepted film side, and pixel count.
const MAX_SIDE: i64 = 32768;
const MAX_PIXELS: i64 = 1 << 28;

/// What the sensor block gives.
pub(super) struct SensorPlan {
    pub camera: CameraDesc,
    pub film: FilmDesc,
    pub spp: u32,
    pub sampler: Option<SamplerKind>,
}

impl<'a> Builder<'a> {
    pub(super) fn integrator(&mut self, e: &'a Elem) -> Result<IntegratorDesc, SceneError> {
        let ty = e.req_attr("type")?;
        let p = Props::new(e, &self.ids, &mut self.warnings)?;
        let mut desc = IntegratorDesc::default();
        let max_depth = p.int("max_depth")?;
        if let Some(d) = max_depth {
            if d < -1 || d > i32::MAX as i64 {
                return Err(e.err(format!("integrator: max_depth {d} is invalid (-1 = unbounded, or >= 0)")));
            }
            desc.max_depth = d as i32;
        }
        if ty == "path" {
            if let Some(r) = p.int("rr_depth")? {
                if !(0..=u32::MAX as i64).contains(&r) {
                    return Err(e.err(format!("integrator: rr_depth {r} is invalid")));
                }
                desc.rr_depth = r as u32;
            }
            desc.hide_emitters = p.bool_or("hide_emitters", false)?;
            p.finish(&mut self.warnings)?;
        } else {
            p.ignore_all();
            let depth = match max_depth {
                Some(d) => format!("its max_depth {d}"),
                None => "max_depth -1 (unbounded)".to_string(),
            };
            self.warnings.push(e.diag(format!("integrator \"{ty}\" not supported: using the path tracer with {depth}")));
        }
        Ok(desc)
    }

    pub(super) fn sensor(&mut self, e: &'a Elem) -> Result<SensorPlan, SceneError> {
        let ty = e.req_attr("type")?;
        match ty {
            "perspective" => {}
            "thinlens" => self
                .warnings
                .push(e.diag("sensor \"thinlens\": depth of field not supported, rendered as a pinhole (perspective)")),
            other => return Err(e.err(format!("unsupported sensor type \"{other}\" (only perspective)"))),
        }
        let p = Props::new(e, &self.ids, &mut self.warnings)?;
        let to_world = p.transform("to_world")?.map_or(Mat4::IDENTITY, |(m, _)| m);
        let fov_axis = match p.string("fov_axis")? {
            None => FovAxis::X,
            Some((a, at)) => match a.to_ascii_lowercase().as_str() {
                "x" => FovAxis::X,
                "y" => FovAxis::Y,
                "diagonal" => FovAxis::Diagonal,
                "smaller" => FovAxis::Smaller,
                "larger" => FovAxis::Larger,
                other => return Err(at.err(format!("unknown fov_axis \"{other}\" (x, y, diagonal, smaller, larger)"))),
            },
        };
        let (fov_degrees, fov_axis) = match (p.float("fov")?, p.string("focal_length")?) {
            (Some(_), Some((_, at))) => return Err(at.err("give either fov or focal_length, not both")),
            (Some(f), None) => (f, fov_axis),
            (None, focal) => {
                // Mitsuba: focal length in 35 mm film equivalent, over the image diagonal.
                let (text, at) = focal.unwrap_or(("50mm", e));
                let mm = super::values::parse_f32(text.trim().trim_end_matches("mm"))
                    .map_err(|m| at.err(format!("focal_length: {m}")))?;
                if mm <= 0.0 {
                    return Err(at.err("focal_length must be positive"));
                }
                let diag = (36.0f32 * 36.0 + 24.0 * 24.0).sqrt();
                (2.0 * (diag / (2.0 * mm)).atan().to_degrees(), FovAxis::Diagonal)
            }
        };
        if !(fov_degrees > 0.0 && fov_degrees < 180.0) {
            return Err(e.err(format!("fov {fov_degrees} must be between 0 and 180 degrees")));
        }
        p.ignore(&["near_clip", "far_clip", "focus_distance", "aperture_radius", "shutter_open", "shutter_close"]);

        let films = p.objects("film");
        let film = match films.first() {
            Some(f) => self.film(f)?,
            None => FilmDesc { width: 768, height: 576, crop: None, filter: FilterDesc::Gaussian { stddev: 0.5 } },
        };
        if films.len() > 1 {
            return Err(films[1].err("a sensor can have only one film"));
        }
        let samplers = p.objects("sampler");
        let (spp, sampler) = match samplers.first() {
            Some(s) => self.sampler(s)?,
            None => (4, None),
        };
        if samplers.len() > 1 {
            return Err(samplers[1].err("a sensor can have only one sampler"));
        }
        p.finish(&mut self.warnings)?;
        Ok(SensorPlan { camera: CameraDesc { to_world, fov_degrees, fov_axis }, film, spp, sampler })
    }

    fn film(&mut self, e: &'a Elem) -> Result<FilmDesc, SceneError> {
        let ty = e.req_attr("type")?;
        if ty != "hdrfilm" {
            self.warnings.push(e.diag(format!("film \"{ty}\" not supported: treated as hdrfilm (linear output)")));
        }
        let p = Props::new(e, &self.ids, &mut self.warnings)?;
        let width = p.int("width")?.unwrap_or(768);
        let height = p.int("height")?.unwrap_or(576);
        check_resolution(e, width, height)?;
        let crop_keys = ["crop_offset_x", "crop_offset_y", "crop_width", "crop_height"];
        let crop = if crop_keys.iter().any(|k| p.has(k)) {
            let ox = p.int("crop_offset_x")?.unwrap_or(0);
            let oy = p.int("crop_offset_y")?.unwrap_or(0);
            let cw = p.int("crop_width")?.unwrap_or(width.saturating_sub(ox));
            let ch = p.int("crop_height")?.unwrap_or(height.saturating_sub(oy));
            if ox < 0 || oy < 0 || cw < 1 || ch < 1 || ox.saturating_add(cw) > width || oy.saturating_add(ch) > height {
                return Err(e.err(format!(
                    "crop window offset ({ox}, {oy}) size {cw} x {ch} does not fit in the {width} x {height} film"
                )));
            }
            Some(CropWindow { offset_x: ox as u32, offset_y: oy as u32, width: cw as u32, height: ch as u32 })
        } else {
            None
        };
        p.ignore(&["gamma", "banner", "pixel_format", "component_format", "file_format", "attach_log"]);
        let filters = p.objects("rfilter");
        let filter = match filters.first() {
            None => FilterDesc::Gaussian { stddev: 0.5 },
            Some(f) => self.rfilter(f)?,
        };
        p.finish(&mut self.warnings)?;
        Ok(FilmDesc { width: width as u32, height: height as u32, crop, filter })
    }

    fn rfilter(&mut self, e: &'a Elem) -> Result<FilterDesc, SceneError> {
        let ty = e.req_attr("type")?;
        let p = Props::new(e, &self.ids, &mut self.warnings)?;
        let f = match ty {
            "box" => FilterDesc::Box,
            "gaussian" => {
                let stddev = p.float_or("stddev", 0.5)?;
                if stddev <= 0.0 {
                    return Err(e.err("gaussian filter stddev must be positive"));
                }
                FilterDesc::Gaussian { stddev }
            }
            other => {
                p.ignore_all();
                self.warnings.push(e.diag(format!("rfilter \"{other}\" not supported: using gaussian (stddev 0.5)")));
                FilterDesc::Gaussian { stddev: 0.5 }
            }
        };
        p.finish(&mut self.warnings)?;
        Ok(f)
    }

    /// The sample count and the sampler: `independent` as it is; Mitsuba's stratified and
    /// low-discrepancy samplers (`stratified`, `multijitter`, `orthogonal`, `ldsampler`,
    /// `sobol`, `halton`, `hammersley`) as the Owen-scrambled Sobol sampler, with a warning
    /// (each is a stratified or QMC design; the points differ, the estimate converges to the
    /// same image); others as independent, with a warning.
    fn sampler(&mut self, e: &'a Elem) -> Result<(u32, Option<SamplerKind>), SceneError> {
        let ty = e.req_attr("type")?;
        let p = Props::new(e, &self.ids, &mut self.warnings)?;
        let spp = p.int("sample_count")?.unwrap_or(4);
        if !(1..=(1 << 24)).contains(&spp) {
            return Err(e.err(format!("sample_count {spp} is invalid (1 ..= 16777216)")));
        }
        let kind = match ty {
            "independent" => SamplerKind::Independent,
            "stratified" | "multijitter" | "orthogonal" | "ldsampler" | "sobol" | "halton" | "hammersley" => {
                p.ignore_all();
                self.warnings.push(e.diag(format!(
                    "sampler \"{ty}\" approximated by the Owen-scrambled Sobol sampler with its sample_count {spp}"
                )));
                SamplerKind::Sobol
            }
            _ => {
                p.ignore_all();
                self.warnings.push(e.diag(format!(
                    "sampler \"{ty}\" not supported: using independent random sampling with its sample_count {spp}"
                )));
                SamplerKind::Independent
            }
        };
        p.ignore(&["seed"]);
        p.finish(&mut self.warnings)?;
        Ok((spp as u32, Some(kind)))
    }
}

fn check_resolution(e: &Elem, width: i64, height: i64) -> Result<(), SceneError> {
    if width < 1 || height < 1 {
        return Err(e.err(format!("film resolution {width} x {height}: width and height must be at least 1")));
    }
    if width > MAX_SIDE || height > MAX_SIDE || width * height > MAX_PIXELS {
        return Err(e.err(format!(
            "film resolution {width} x {height} is too large (at most {MAX_SIDE} per side and 2^28 pixels)"
        )));
    }
    Ok(())
}
