//! pbrt-v4 parameter lists (`"type name" [values]`, file-format documentation "Parameter
//! lists") with typed, use-tracked lookups: a parameter no one asked for becomes a warning.

use std::cell::Cell;
use std::path::Path;
use std::sync::Arc;

use glam::{Vec2, Vec3};

use skyport::{Diagnostic, Rgb, SceneError};

/// A place in a scene file.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Loc {
    /// The file.
    pub file: Arc<Path>,
    /// 1-based line.
    pub line: u32,
}

impl Loc {
    /// An error at this place.
    pub fn err(&self, message: impl Into<String>) -> SceneError {
        SceneError::new(&*self.file, Some(self.line), message)
    }

    /// A warning at this place.
    pub fn diag(&self, message: impl Into<String>) -> Diagnostic {
        Diagnostic::new(&*self.file, Some(self.line), message)
    }
}

/// The declared type of a parameter (pbrt-v4's names; `point`, `vector`, `normal` and `color`
/// are accepted as the pbrt-v3 spellings of `point3`, `vector3`, `normal3` and `rgb`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum ParamType {
    /// `integer`
    Integer,
    /// `float`
    Float,
    /// `point2`
    Point2,
    /// `vector2`
    Vector2,
    /// `point3`
    Point3,
    /// `vector3`
    Vector3,
    /// `normal3`
    Normal3,
    /// `rgb`
    Rgb,
    /// `blackbody` (a temperature in kelvin)
    Blackbody,
    /// `spectrum` (a named spectrum, a file, or wavelength-value pairs)
    Spectrum,
    /// `bool`
    Bool,
    /// `string`
    String,
    /// `texture` (the name of a texture)
    Texture,
}

impl ParamType {
    /// Parses a type name.
    pub fn from_name(name: &str) -> Option<ParamType> {
        Some(match name {
            "integer" => ParamType::Integer,
            "float" => ParamType::Float,
            "point2" => ParamType::Point2,
            "vector2" => ParamType::Vector2,
            "point3" | "point" => ParamType::Point3,
            "vector3" | "vector" => ParamType::Vector3,
            "normal3" | "normal" => ParamType::Normal3,
            "rgb" | "color" => ParamType::Rgb,
            "blackbody" => ParamType::Blackbody,
            "spectrum" => ParamType::Spectrum,
            "bool" => ParamType::Bool,
            "string" => ParamType::String,
            "texture" => ParamType::Texture,
            _ => return None,
        })
    }

    /// The pbrt-v4 name.
    pub fn name(self) -> &'static str {
        match self {
            ParamType::Integer => "integer",
            ParamType::Float => "float",
            ParamType::Point2 => "point2",
            ParamType::Vector2 => "vector2",
            ParamType::Point3 => "point3",
            ParamType::Vector3 => "vector3",
            ParamType::Normal3 => "normal3",
            ParamType::Rgb => "rgb",
            ParamType::Blackbody => "blackbody",
            ParamType::Spectrum => "spectrum",
            ParamType::Bool => "bool",
            ParamType::String => "string",
            ParamType::Texture => "texture",
        }
    }

    /// True for types whose values are numbers.
    pub fn is_numeric(self) -> bool {
        !matches!(self, ParamType::Bool | ParamType::String | ParamType::Texture | ParamType::Spectrum)
    }
}

/// The values of a parameter.
#[derive(Clone, Debug, PartialEq)]
pub enum Values {
    /// Numbers.
    Num(Vec<f64>),
    /// Strings.
    Str(Vec<String>),
    /// Booleans.
    Bool(Vec<bool>),
}

impl Values {
    fn len(&self) -> usize {
        match self {
            Values::Num(v) => v.len(),
            Values::Str(v) => v.len(),
            Values::Bool(v) => v.len(),
        }
    }
}

/// One `"type name" values` entry.
#[derive(Clone, Debug)]
pub struct Param {
    /// Declared type.
    pub ty: ParamType,
    /// Name.
    pub name: String,
    /// Values.
    pub values: Values,
    /// Where it was written.
    pub loc: Loc,
    used: Cell<bool>,
}

impl Param {
    /// A parameter (not yet used).
    pub fn new(ty: ParamType, name: String, values: Values, loc: Loc) -> Self {
        Self { ty, name, values, loc, used: Cell::new(false) }
    }

    fn describe(&self) -> String {
        format!("\"{} {}\"", self.ty.name(), self.name)
    }
}

/// A spectrum-valued parameter as written.
#[derive(Clone, Debug, PartialEq)]
pub enum SpectrumValue {
    /// `rgb`, or a grey `float`.
    Rgb(Rgb),
    /// `blackbody` at this temperature (kelvin).
    Blackbody(f32),
    /// `spectrum` naming a built-in spectrum (`metal-Cu-eta`, `glass-BK7`, `stdillum-D65`, ...)
    /// or a file.
    Named(String),
    /// `spectrum` given as (wavelength in nm, value) pairs.
    Samples(Vec<(f32, f32)>),
    /// `texture`: the name of a texture.
    Texture(String),
}

/// The parameters of one directive.
#[derive(Clone, Debug, Default)]
pub struct ParamList {
    params: Vec<Param>,
}

impl ParamList {
    /// A list from parsed parameters.
    pub fn new(params: Vec<Param>) -> Self {
        Self { params }
    }

    /// Adds the parameters of `defaults` whose names this list lacks (pbrt-v4's `Attribute`).
    /// They count as used: a default that a directive has no use for is not reported.
    pub fn with_defaults(mut self, defaults: &ParamList) -> Self {
        for d in &defaults.params {
            if !self.params.iter().any(|p| p.name == d.name) {
                let p = Param::new(d.ty, d.name.clone(), d.values.clone(), d.loc.clone());
                p.used.set(true);
                self.params.push(p);
            }
        }
        self
    }

    /// Merges `other` into this list, its entries replacing same-named ones (repeated
    /// `Attribute` directives).
    pub fn merge(&mut self, other: ParamList) {
        for p in other.params {
            self.params.retain(|q| q.name != p.name);
            self.params.push(p);
        }
    }

    /// True when a parameter of that name is present.
    pub fn has(&self, name: &str) -> bool {
        self.params.iter().any(|p| p.name == name)
    }

    /// Where parameter `name` was written, if present (does not mark it used).
    pub fn loc_of(&self, name: &str) -> Option<&Loc> {
        self.params.iter().find(|p| p.name == name).map(|p| &p.loc)
    }

    /// The parameter `name` if its type is one of `types`; an error naming both when the
    /// parameter exists with another type.
    fn get(&self, name: &str, types: &[ParamType]) -> Result<Option<&Param>, SceneError> {
        let Some(p) = self.params.iter().rev().find(|p| p.name == name) else { return Ok(None) };
        p.used.set(true);
        if !types.contains(&p.ty) {
            let want: Vec<_> = types.iter().map(|t| t.name()).collect();
            return Err(p.loc.err(format!("parameter {} has the wrong type: expected {}", p.describe(), want.join(" or "))));
        }
        Ok(Some(p))
    }

    fn numbers(p: &Param) -> Result<&[f64], SceneError> {
        match &p.values {
            Values::Num(v) => Ok(v),
            _ => Err(p.loc.err(format!("parameter {} needs numbers", p.describe()))),
        }
    }

    fn one_number(&self, name: &str, ty: ParamType) -> Result<Option<(f64, &Loc)>, SceneError> {
        let Some(p) = self.get(name, &[ty])? else { return Ok(None) };
        let v = Self::numbers(p)?;
        if v.len() != 1 {
            return Err(p.loc.err(format!("parameter {} needs one value, found {}", p.describe(), v.len())));
        }
        Ok(Some((v[0], &p.loc)))
    }

    /// A single `float`.
    pub fn float(&self, name: &str) -> Result<Option<f32>, SceneError> {
        Ok(self.one_number(name, ParamType::Float)?.map(|(v, _)| v as f32))
    }

    /// A single `float`, or `default`.
    pub fn float_or(&self, name: &str, default: f32) -> Result<f32, SceneError> {
        Ok(self.float(name)?.unwrap_or(default))
    }

    /// A single `integer`.
    pub fn int(&self, name: &str) -> Result<Option<(i64, &Loc)>, SceneError> {
        Ok(self.one_number(name, ParamType::Integer)?.map(|(v, l)| (v as i64, l)))
    }

    /// A `float` array.
    pub fn floats(&self, name: &str) -> Result<Option<(Vec<f32>, &Loc)>, SceneError> {
        let Some(p) = self.get(name, &[ParamType::Float])? else { return Ok(None) };
        Ok(Some((Self::numbers(p)?.iter().map(|&v| v as f32).collect(), &p.loc)))
    }

    /// An `integer` array.
    pub fn ints(&self, name: &str) -> Result<Option<(Vec<i64>, &Loc)>, SceneError> {
        let Some(p) = self.get(name, &[ParamType::Integer])? else { return Ok(None) };
        Ok(Some((Self::numbers(p)?.iter().map(|&v| v as i64).collect(), &p.loc)))
    }

    /// A single `bool`, or `default`.
    pub fn bool_or(&self, name: &str, default: bool) -> Result<bool, SceneError> {
        let Some(p) = self.get(name, &[ParamType::Bool])? else { return Ok(default) };
        match &p.values {
            Values::Bool(v) if v.len() == 1 => Ok(v[0]),
            _ => Err(p.loc.err(format!("parameter {} needs one value, true or false", p.describe()))),
        }
    }

    /// A single `string`.
    pub fn string(&self, name: &str) -> Result<Option<(&str, &Loc)>, SceneError> {
        let Some(p) = self.get(name, &[ParamType::String])? else { return Ok(None) };
        Self::one_string(p).map(|s| Some((s, &p.loc)))
    }

    /// A list of `string`s.
    pub fn strings(&self, name: &str) -> Result<Option<(&[String], &Loc)>, SceneError> {
        let Some(p) = self.get(name, &[ParamType::String])? else { return Ok(None) };
        match &p.values {
            Values::Str(v) => Ok(Some((v.as_slice(), &p.loc))),
            _ => Err(p.loc.err(format!("parameter {} needs strings", p.describe()))),
        }
    }

    fn one_string(p: &Param) -> Result<&str, SceneError> {
        match &p.values {
            Values::Str(v) if v.len() == 1 => Ok(&v[0]),
            _ => Err(p.loc.err(format!("parameter {} needs one string", p.describe()))),
        }
    }

    /// Triples of numbers of one of the given types (`point3`, `normal3`, ...).
    pub fn vec3s(&self, name: &str, types: &[ParamType]) -> Result<Option<(Vec<Vec3>, &Loc)>, SceneError> {
        let Some(p) = self.get(name, types)? else { return Ok(None) };
        let v = Self::numbers(p)?;
        if v.len() % 3 != 0 {
            return Err(p.loc.err(format!("parameter {} has {} values, not a multiple of 3", p.describe(), v.len())));
        }
        Ok(Some((v.chunks_exact(3).map(|c| Vec3::new(c[0] as f32, c[1] as f32, c[2] as f32)).collect(), &p.loc)))
    }

    /// Pairs of numbers (`point2`; pbrt-v3's `float uv` is accepted too).
    pub fn vec2s(&self, name: &str) -> Result<Option<(Vec<Vec2>, &Loc)>, SceneError> {
        let Some(p) = self.get(name, &[ParamType::Point2, ParamType::Vector2, ParamType::Float])? else { return Ok(None) };
        let v = Self::numbers(p)?;
        if v.len() % 2 != 0 {
            return Err(p.loc.err(format!("parameter {} has {} values, not a multiple of 2", p.describe(), v.len())));
        }
        Ok(Some((v.chunks_exact(2).map(|c| Vec2::new(c[0] as f32, c[1] as f32)).collect(), &p.loc)))
    }

    /// A spectrum-like parameter: `rgb`, `blackbody`, `spectrum`, `texture`, or a grey
    /// `float` (accepted where `float_ok`).
    pub fn spectrum(&self, name: &str, float_ok: bool) -> Result<Option<(SpectrumValue, &Loc)>, SceneError> {
        let mut types = vec![ParamType::Rgb, ParamType::Blackbody, ParamType::Spectrum, ParamType::Texture];
        if float_ok {
            types.push(ParamType::Float);
        }
        let Some(p) = self.get(name, &types)? else { return Ok(None) };
        let value = match p.ty {
            ParamType::Rgb => {
                let v = Self::numbers(p)?;
                if v.len() != 3 {
                    return Err(p.loc.err(format!("parameter {} needs 3 values, found {}", p.describe(), v.len())));
                }
                SpectrumValue::Rgb(Rgb::new(v[0] as f32, v[1] as f32, v[2] as f32))
            }
            ParamType::Float => {
                let v = Self::numbers(p)?;
                if v.len() != 1 {
                    return Err(p.loc.err(format!("parameter {} needs one value, found {}", p.describe(), v.len())));
                }
                SpectrumValue::Rgb(Rgb::splat(v[0] as f32))
            }
            ParamType::Blackbody => {
                let v = Self::numbers(p)?;
                if v.len() != 1 {
                    return Err(p.loc.err(format!("parameter {} needs one temperature, found {} values", p.describe(), v.len())));
                }
                SpectrumValue::Blackbody(v[0] as f32)
            }
            ParamType::Texture => SpectrumValue::Texture(Self::one_string(p)?.to_string()),
            _ => match &p.values {
                Values::Str(_) => SpectrumValue::Named(Self::one_string(p)?.to_string()),
                Values::Num(v) => {
                    if v.len() < 2 || v.len() % 2 != 0 {
                        return Err(p.loc.err(format!(
                            "parameter {} needs (wavelength, value) pairs, found {} values",
                            p.describe(),
                            v.len()
                        )));
                    }
                    SpectrumValue::Samples(v.chunks_exact(2).map(|c| (c[0] as f32, c[1] as f32)).collect())
                }
                Values::Bool(_) => return Err(p.loc.err(format!("parameter {} cannot be a bool", p.describe()))),
            },
        };
        Ok(Some((value, &p.loc)))
    }

    /// A float-like parameter: a `float` or the name of a float `texture`.
    pub fn float_or_texture(&self, name: &str) -> Result<Option<(FloatValue, &Loc)>, SceneError> {
        let Some(p) = self.get(name, &[ParamType::Float, ParamType::Texture])? else { return Ok(None) };
        let v = match p.ty {
            ParamType::Float => {
                let v = Self::numbers(p)?;
                if v.len() != 1 {
                    return Err(p.loc.err(format!("parameter {} needs one value, found {}", p.describe(), v.len())));
                }
                FloatValue::Constant(v[0] as f32)
            }
            _ => FloatValue::Texture(Self::one_string(p)?.to_string()),
        };
        Ok(Some((v, &p.loc)))
    }

    /// Marks parameters as used without reading them (recognised but without effect here).
    pub fn ignore(&self, names: &[&str]) {
        for p in &self.params {
            if names.contains(&p.name.as_str()) {
                p.used.set(true);
            }
        }
    }

    /// Warnings for every parameter nothing asked for, naming `what` (e.g. `Shape "sphere"`).
    pub fn unused(&self, what: &str) -> Vec<Diagnostic> {
        self.params
            .iter()
            .filter(|p| !p.used.get())
            .map(|p| p.loc.diag(format!("{what}: parameter {} is not supported here, ignored", p.describe())))
            .collect()
    }

    /// Checks the value count rule of every parameter (at least one value).
    pub fn check_counts(&self) -> Result<(), SceneError> {
        match self.params.iter().find(|p| p.values.len() == 0) {
            Some(p) => Err(p.loc.err(format!("parameter {} has no values", p.describe()))),
            None => Ok(()),
        }
    }
}

/// A float-valued parameter as written.
#[derive(Clone, Debug, PartialEq)]
pub enum FloatValue {
    /// A number.
    Constant(f32),
    /// The name of a float texture.
    Texture(String),
}
