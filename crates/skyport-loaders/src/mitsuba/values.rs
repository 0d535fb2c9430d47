//! Parameter values of a plugin element (`<float>`, `<rgb>`, `<transform>`, nested objects and
//! `<ref>`s), parsed and type-checked, with tracking of which ones the plugin used so that the
//! rest can be reported as unknown.

use std::cell::Cell;
use std::collections::HashMap;

use glam::{Mat3, Mat4, Vec3};

use super::xml::Elem;
use skyport::spectrum::srgb_to_linear;
use skyport::{Diagnostic, Rgb, SceneError};

/// Elements that are objects (plugins) rather than values.
pub(super) const OBJECT_TAGS: &[&str] = &[
    "bsdf", "texture", "emitter", "shape", "sensor", "film", "rfilter", "sampler", "integrator", "medium", "phase",
    "volume",
];

/// Elements that are values.
pub(super) const VALUE_TAGS: &[&str] =
    &["float", "integer", "boolean", "string", "rgb", "color", "srgb", "spectrum", "point", "vector", "transform"];

/// Every element with an `id`, for `<ref>`.
pub(super) type Ids<'a> = HashMap<&'a str, &'a Elem>;

/// Collects the ids of the whole tree; a duplicate id is an error.
pub(super) fn collect_ids<'a>(root: &'a Elem, ids: &mut Ids<'a>) -> Result<(), SceneError> {
    for child in &root.children {
        if let Some(id) = child.attr("id") {
            if OBJECT_TAGS.contains(&child.tag.as_str()) {
                if let Some(prev) = ids.insert(id, child) {
                    return Err(child.err(format!(
                        "duplicate id \"{id}\" (first defined at {}:{})",
                        prev.file.display(),
                        prev.line
                    )));
                }
            }
        }
        collect_ids(child, ids)?;
    }
    Ok(())
}

/// A parsed parameter value.
#[derive(Debug)]
pub(super) enum Val<'a> {
    Float(f32),
    Int(i64),
    Bool(bool),
    Str(String),
    Color(Rgb),
    Vec3(Vec3),
    Transform(Mat4),
    Obj(&'a Elem),
}

impl Val<'_> {
    fn kind(&self) -> &'static str {
        match self {
            Val::Float(_) => "float",
            Val::Int(_) => "integer",
            Val::Bool(_) => "boolean",
            Val::Str(_) => "string",
            Val::Color(_) => "colour",
            Val::Vec3(_) => "point/vector",
            Val::Transform(_) => "transform",
            Val::Obj(e) => match e.tag.as_str() {
                "texture" => "texture",
                _ => "object",
            },
        }
    }
}

pub(super) struct Prop<'a> {
    pub name: Option<String>,
    pub val: Val<'a>,
    pub elem: &'a Elem,
    used: Cell<bool>,
}

/// The parameters of one plugin element.
pub(super) struct Props<'a> {
    pub plugin: &'a Elem,
    pub props: Vec<Prop<'a>>,
}

impl<'a> Props<'a> {
    /// Parses the children of `plugin`. Spectra given as wavelength lists add a warning.
    pub fn new(plugin: &'a Elem, ids: &Ids<'a>, warnings: &mut Vec<Diagnostic>) -> Result<Self, SceneError> {
        let mut props: Vec<Prop<'a>> = Vec::new();
        for child in &plugin.children {
            let tag = child.tag.as_str();
            let (name, val) = if OBJECT_TAGS.contains(&tag) {
                (child.attr("name").map(str::to_string), Val::Obj(child))
            } else if tag == "ref" {
                let id = child.req_attr("id")?;
                let target = ids.get(id).ok_or_else(|| child.err(format!("<ref>: unknown id \"{id}\"")))?;
                (child.attr("name").map(str::to_string), Val::Obj(target))
            } else {
                let name = child.req_attr("name")?.to_string();
                let val = parse_value(child, warnings)?;
                (Some(name), val)
            };
            if let Some(n) = &name {
                if let Some(prev) = props.iter().find(|p| p.name.as_deref() == Some(n.as_str())) {
                    return Err(child.err(format!(
                        "{}: parameter \"{n}\" given twice (also at line {})",
                        plugin.describe(),
                        prev.elem.line
                    )));
                }
            }
            props.push(Prop { name, val, elem: child, used: Cell::new(false) });
        }
        Ok(Self { plugin, props })
    }

    /// The value parameters of an element whose other children are plugins (the `<scene>`).
    pub fn new_values_only(plugin: &'a Elem, warnings: &mut Vec<Diagnostic>) -> Result<Self, SceneError> {
        let mut props: Vec<Prop<'a>> = Vec::new();
        for child in plugin.children.iter().filter(|c| VALUE_TAGS.contains(&c.tag.as_str())) {
            let name = child.req_attr("name")?.to_string();
            if let Some(prev) = props.iter().find(|p| p.name.as_deref() == Some(name.as_str())) {
                return Err(child.err(format!("parameter \"{name}\" given twice (also at line {})", prev.elem.line)));
            }
            let val = parse_value(child, warnings)?;
            props.push(Prop { name: Some(name), val, elem: child, used: Cell::new(false) });
        }
        Ok(Self { plugin, props })
    }

    fn find(&self, name: &str) -> Option<&Prop<'a>> {
        let p = self.props.iter().find(|p| p.name.as_deref() == Some(name))?;
        p.used.set(true);
        Some(p)
    }

    pub fn has(&self, name: &str) -> bool {
        self.props.iter().any(|p| p.name.as_deref() == Some(name))
    }

    /// Marks parameters as used without reading them (silently ignored parameters).
    pub fn ignore(&self, names: &[&str]) {
        for p in &self.props {
            if p.name.as_deref().is_some_and(|n| names.contains(&n)) {
                p.used.set(true);
            }
        }
    }

    /// Marks every parameter as used (a block that is ignored as a whole).
    pub fn ignore_all(&self) {
        for p in &self.props {
            p.used.set(true);
        }
    }

    fn type_err(&self, p: &Prop, expected: &str) -> SceneError {
        p.elem.err(format!(
            "{}: parameter \"{}\" must be a {expected}, not a {}",
            self.plugin.describe(),
            p.name.as_deref().unwrap_or(""),
            p.val.kind()
        ))
    }

    pub fn float(&self, name: &str) -> Result<Option<f32>, SceneError> {
        self.find(name).map(|p| self.float_value(p)).transpose()
    }

    /// The value of `p` (one of these props) as a float.
    pub fn float_value(&self, p: &Prop) -> Result<f32, SceneError> {
        match &p.val {
            Val::Float(v) => Ok(*v),
            Val::Int(v) => Ok(*v as f32),
            _ => Err(self.type_err(p, "float")),
        }
    }

    pub fn float_or(&self, name: &str, default: f32) -> Result<f32, SceneError> {
        Ok(self.float(name)?.unwrap_or(default))
    }

    pub fn int(&self, name: &str) -> Result<Option<i64>, SceneError> {
        match self.find(name) {
            None => Ok(None),
            Some(p) => match &p.val {
                Val::Int(v) => Ok(Some(*v)),
                _ => Err(self.type_err(p, "integer")),
            },
        }
    }

    pub fn bool(&self, name: &str) -> Result<Option<bool>, SceneError> {
        match self.find(name) {
            None => Ok(None),
            Some(p) => match &p.val {
                Val::Bool(v) => Ok(Some(*v)),
                _ => Err(self.type_err(p, "boolean")),
            },
        }
    }

    pub fn bool_or(&self, name: &str, default: bool) -> Result<bool, SceneError> {
        Ok(self.bool(name)?.unwrap_or(default))
    }

    pub fn string(&self, name: &str) -> Result<Option<(&str, &'a Elem)>, SceneError> {
        match self.find(name) {
            None => Ok(None),
            Some(p) => match &p.val {
                Val::Str(v) => Ok(Some((v.as_str(), p.elem))),
                _ => Err(self.type_err(p, "string")),
            },
        }
    }

    /// A constant colour (an `rgb`/`spectrum` or a single float).
    pub fn color(&self, name: &str) -> Result<Option<Rgb>, SceneError> {
        self.find(name).map(|p| self.color_value(p)).transpose()
    }

    /// The value of `p` (one of these props) as a constant colour.
    pub fn color_value(&self, p: &Prop) -> Result<Rgb, SceneError> {
        match &p.val {
            Val::Color(c) => Ok(*c),
            Val::Float(v) => Ok(Rgb::splat(*v)),
            Val::Int(v) => Ok(Rgb::splat(*v as f32)),
            _ => Err(self.type_err(p, "colour (rgb, spectrum or float)")),
        }
    }

    pub fn vec3(&self, name: &str) -> Result<Option<Vec3>, SceneError> {
        match self.find(name) {
            None => Ok(None),
            Some(p) => match &p.val {
                Val::Vec3(v) => Ok(Some(*v)),
                _ => Err(self.type_err(p, "point or vector")),
            },
        }
    }

    pub fn transform(&self, name: &str) -> Result<Option<(Mat4, &'a Elem)>, SceneError> {
        match self.find(name) {
            None => Ok(None),
            Some(p) => match &p.val {
                Val::Transform(m) => Ok(Some((*m, p.elem))),
                _ => Err(self.type_err(p, "transform")),
            },
        }
    }

    /// The named parameter, whatever its type (for textures: a colour or a texture object).
    pub fn get(&self, name: &str) -> Option<&Prop<'a>> {
        self.find(name)
    }

    /// Nested objects with the given tag (named or not), marked used.
    pub fn objects(&self, tag: &str) -> Vec<&'a Elem> {
        self.props
            .iter()
            .filter_map(|p| match p.val {
                Val::Obj(e) if e.tag == tag => {
                    p.used.set(true);
                    Some(e)
                }
                _ => None,
            })
            .collect()
    }

    /// Warnings for parameters nobody read; unknown nested objects are errors (their content
    /// would be lost).
    pub fn finish(&self, warnings: &mut Vec<Diagnostic>) -> Result<(), SceneError> {
        for p in self.props.iter().filter(|p| !p.used.get()) {
            match (&p.val, &p.name) {
                (Val::Obj(e), _) => {
                    return Err(p.elem.err(format!("{}: unexpected nested {} here", self.plugin.describe(), e.describe())))
                }
                (_, Some(name)) => warnings.push(p.elem.diag(format!(
                    "{}: unknown parameter \"{name}\" ignored",
                    self.plugin.describe()
                ))),
                (_, None) => {}
            }
        }
        Ok(())
    }
}

/// Parses a number: finite, decimal.
pub(super) fn parse_f32(s: &str) -> Result<f32, String> {
    let t = s.trim();
    match t.parse::<f32>() {
        Ok(v) if v.is_finite() => Ok(v),
        Ok(_) => Err(format!("\"{t}\" is not a finite number")),
        Err(_) => Err(format!("\"{t}\" is not a number")),
    }
}

/// Parses a list of numbers separated by commas and/or white space.
pub(super) fn parse_list(s: &str) -> Result<Vec<f32>, String> {
    s.split(|c: char| c == ',' || c.is_whitespace()).filter(|w| !w.is_empty()).map(parse_f32).collect()
}

fn parse_value<'a>(e: &'a Elem, warnings: &mut Vec<Diagnostic>) -> Result<Val<'a>, SceneError> {
    let at = |msg: String| e.err(format!("<{} name=\"{}\">: {msg}", e.tag, e.attr("name").unwrap_or("")));
    let value = || e.req_attr("value");
    Ok(match e.tag.as_str() {
        "float" => Val::Float(parse_f32(value()?).map_err(at)?),
        "integer" => {
            let v = value()?.trim();
            Val::Int(v.parse::<i64>().map_err(|_| at(format!("\"{v}\" is not an integer")))?)
        }
        "boolean" => {
            let v = value()?.trim();
            match v.to_ascii_lowercase().as_str() {
                "true" => Val::Bool(true),
                "false" => Val::Bool(false),
                _ => return Err(at(format!("\"{v}\" is not a boolean (true or false)"))),
            }
        }
        "string" => Val::Str(value()?.to_string()),
        "rgb" | "color" | "srgb" => {
            let v = parse_list(value()?).map_err(at)?;
            let c = match v.as_slice() {
                [g] => Rgb::splat(*g),
                [r, g, b] => Rgb::new(*r, *g, *b),
                _ => return Err(at(format!("expected 1 or 3 values, found {}", v.len()))),
            };
            if e.tag == "srgb" {
                Val::Color(Rgb::new(srgb_to_linear(c.x), srgb_to_linear(c.y), srgb_to_linear(c.z)))
            } else {
                Val::Color(c)
            }
        }
        "spectrum" => {
            if e.attr("filename").is_some() {
                return Err(at("spectra from files are not supported".into()));
            }
            let v = value()?;
            if v.contains(':') {
                let mut values = Vec::new();
                for pair in v.split(',').map(str::trim).filter(|p| !p.is_empty()) {
                    let (_, val) = pair.split_once(':').ok_or_else(|| at(format!("\"{pair}\" is not wavelength:value")))?;
                    values.push(parse_f32(val).map_err(at)?);
                }
                if values.is_empty() {
                    return Err(at("empty spectrum".into()));
                }
                let mean = values.iter().sum::<f32>() / values.len() as f32;
                warnings.push(e.diag(format!(
                    "<spectrum name=\"{}\">: wavelength list converted to grey {mean} (the average; no spectral rendering)",
                    e.attr("name").unwrap_or("")
                )));
                Val::Color(Rgb::splat(mean))
            } else {
                let v = parse_list(v).map_err(at)?;
                match v.as_slice() {
                    [g] => Val::Color(Rgb::splat(*g)),
                    _ => return Err(at("expected one value or a wavelength:value list".into())),
                }
            }
        }
        "point" | "vector" => Val::Vec3(parse_xyz(e, 0.0).map_err(at)?),
        "transform" => Val::Transform(parse_transform(e)?),
        other => return Err(e.err(format!("unknown element <{other}> (not a value type Mitsuba knows)"))),
    })
}

/// `x`, `y`, `z` attributes (each defaulting to `default`) or `value="x, y, z"`.
fn parse_xyz(e: &Elem, default: f32) -> Result<Vec3, String> {
    if let Some(v) = e.attr("value") {
        let v = parse_list(v)?;
        return match v.as_slice() {
            [x, y, z] => Ok(Vec3::new(*x, *y, *z)),
            [s] if e.tag == "scale" => Ok(Vec3::splat(*s)),
            _ => Err(format!("expected 3 values, found {}", v.len())),
        };
    }
    let get = |k: &str| e.attr(k).map_or(Ok(default), parse_f32);
    Ok(Vec3::new(get("x")?, get("y")?, get("z")?))
}

fn parse_point_attr(e: &Elem, name: &str) -> Result<Option<Vec3>, SceneError> {
    let Some(v) = e.attr(name) else { return Ok(None) };
    let v = parse_list(v).map_err(|m| e.err(format!("<{}>: {name}: {m}", e.tag)))?;
    match v.as_slice() {
        [x, y, z] => Ok(Some(Vec3::new(*x, *y, *z))),
        _ => Err(e.err(format!("<{}>: {name} needs 3 values, found {}", e.tag, v.len()))),
    }
}

/// Mitsuba's look-at: columns left = normalize(up x dir), up' = dir x left, dir, origin.
pub(super) fn look_at(origin: Vec3, target: Vec3, up: Vec3) -> Option<Mat4> {
    let dir = (target - origin).try_normalize()?;
    let left = up.cross(dir).try_normalize()?;
    let new_up = dir.cross(left);
    Some(Mat4::from_cols(left.extend(0.0), new_up.extend(0.0), dir.extend(0.0), origin.extend(1.0)))
}

/// A `<transform>`: its operations composed in document order, each new one applied after
/// the previous ones (M = op * M).
pub(super) fn parse_transform(t: &Elem) -> Result<Mat4, SceneError> {
    let mut m = Mat4::IDENTITY;
    for op in &t.children {
        let at = |msg: String| op.err(format!("<{}>: {msg}", op.tag));
        let step = match op.tag.as_str() {
            "translate" => Mat4::from_translation(parse_xyz(op, 0.0).map_err(at)?),
            "scale" => {
                let s = parse_xyz(op, 1.0).map_err(at)?;
                Mat4::from_scale(s)
            }
            "rotate" => {
                let axis = parse_xyz(op, 0.0).map_err(at)?;
                let angle = parse_f32(op.req_attr("angle")?).map_err(at)?;
                let axis = axis.try_normalize().ok_or_else(|| at("rotation axis is zero".into()))?;
                Mat4::from_axis_angle(axis, angle.to_radians())
            }
            "matrix" => {
                let v = parse_list(op.req_attr("value")?).map_err(at)?;
                match v.len() {
                    16 => Mat4::from_cols_slice(&v).transpose(),
                    9 => Mat4::from_mat3(Mat3::from_cols_slice(&v).transpose()),
                    n => return Err(at(format!("expected 16 (or 9) values, found {n}"))),
                }
            }
            "lookat" => {
                let origin = parse_point_attr(op, "origin")?.ok_or_else(|| op.err("<lookat> needs an origin"))?;
                let target = parse_point_attr(op, "target")?.ok_or_else(|| op.err("<lookat> needs a target"))?;
                let up = match parse_point_attr(op, "up")? {
                    Some(u) => u,
                    None => {
                        let d = target - origin;
                        if d.cross(Vec3::Y).length_squared() > 1e-12 * d.length_squared() { Vec3::Y } else { Vec3::X }
                    }
                };
                look_at(origin, target, up).ok_or_else(|| {
                    op.err("<lookat>: degenerate (origin equals target, or up is parallel to the view direction)")
                })?
            }
            other => return Err(op.err(format!("unknown transform operation <{other}>"))),
        };
        m = step * m;
    }
    if !m.is_finite() {
        return Err(t.err("transform is not finite"));
    }
    Ok(m)
}
