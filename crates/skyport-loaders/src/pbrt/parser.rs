//! The pbrt-v4 directive parser: reads the token stream of a scene file and its `Include`s /
//! `Import`s, keeps pbrt's graphics state (pbrt-v4 `BasicSceneBuilder`: CTM, reverse
//! orientation, material, area light, `Attribute` defaults, named coordinate systems) and
//! records every camera, shape, light, material, texture and object instance with the
//! transform in effect, for the builder to turn into a scene.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;

use glam::{Mat4, Vec3};

use super::params::{Loc, Param, ParamList, ParamType, Values};
use super::tokenizer::{Token, TokenKind, Tokenizer};
use skyport::{Diagnostic, SceneError};

/// Deepest `Include` / `Import` nesting accepted (a cycle would otherwise recurse forever).
const MAX_INCLUDE_DEPTH: usize = 32;

/// A transform with its inverse, as pbrt keeps them (pbrt-v4 book, section 3.10).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transform {
    /// The matrix (column vectors: `p' = m * p`).
    pub m: Mat4,
    /// Its inverse.
    pub inv: Mat4,
}

impl Transform {
    /// The identity.
    pub const IDENTITY: Transform = Transform { m: Mat4::IDENTITY, inv: Mat4::IDENTITY };

    /// A transform from a matrix, inverted numerically; `None` when singular.
    pub fn from_matrix(m: Mat4) -> Option<Transform> {
        let det = m.determinant();
        if !m.is_finite() || det == 0.0 || !det.is_finite() {
            return None;
        }
        let inv = m.inverse();
        inv.is_finite().then_some(Transform { m, inv })
    }

    /// `self * other` (apply `other` first).
    pub fn then(&self, other: &Transform) -> Transform {
        Transform { m: self.m * other.m, inv: other.inv * self.inv }
    }

    /// The inverse transform.
    pub fn inverse(&self) -> Transform {
        Transform { m: self.inv, inv: self.m }
    }

    /// True when the transform mirrors (negative determinant of its linear part: pbrt's
    /// `SwapsHandedness`).
    pub fn swaps_handedness(&self) -> bool {
        glam::Mat3::from_mat4(self.m).determinant() < 0.0
    }
}

/// A directive's type name and parameters (Camera, Film, Sampler, lights, ...).
#[derive(Clone, Debug)]
pub struct Record {
    /// The type, e.g. `perspective`.
    pub ty: String,
    /// Its parameters (with `Attribute` defaults merged in).
    pub params: ParamList,
    /// Where the directive is.
    pub loc: Loc,
}

/// Which material a shape uses.
#[derive(Clone, Debug, PartialEq)]
pub enum MaterialRef {
    /// pbrt's default: `diffuse` with reflectance 0.5.
    Default,
    /// An anonymous `Material` directive (index into [`ParsedScene::materials`]).
    Anonymous(usize),
    /// `NamedMaterial` (resolved after parsing: pbrt-v4 allows forward references).
    Named(String, Loc),
}

/// A `Shape` with the state it was created in.
#[derive(Clone, Debug)]
pub struct ShapeRecord {
    /// Shape type and parameters.
    pub shape: Record,
    /// Object to world (for shapes inside `ObjectBegin`: object to instance).
    pub to_world: Transform,
    /// `ReverseOrientation` in effect.
    pub reverse_orientation: bool,
    /// The material.
    pub material: MaterialRef,
    /// The `AreaLightSource` in effect.
    pub area_light: Option<Record>,
}

/// An `ObjectInstance`.
#[derive(Clone, Debug)]
pub struct InstanceRecord {
    /// The object's name.
    pub name: String,
    /// Instance to world.
    pub to_world: Transform,
    /// Where the directive is.
    pub loc: Loc,
}

/// A `LightSource` with its light-to-world transform.
#[derive(Clone, Debug)]
pub struct LightRecord {
    /// Type and parameters.
    pub light: Record,
    /// Light to world (the CTM at the directive).
    pub to_world: Transform,
}

/// Which namespace a `Texture` lives in (pbrt keeps float and spectrum textures apart).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum TextureKind {
    /// `"float"` textures.
    Float,
    /// `"spectrum"` textures.
    Spectrum,
}

/// A `Texture` directive.
#[derive(Clone, Debug)]
pub struct TextureRecord {
    /// Class (`imagemap`, `constant`, `scale`, ...) and parameters.
    pub texture: Record,
}

/// Everything read from a scene file and its includes.
#[derive(Debug, Default)]
pub struct ParsedScene {
    /// `Camera` and the camera-from-world transform (the CTM at the directive).
    pub camera: Option<(Record, Transform)>,
    /// `Film`.
    pub film: Option<Record>,
    /// `Sampler`.
    pub sampler: Option<Record>,
    /// `Integrator`.
    pub integrator: Option<Record>,
    /// `PixelFilter`.
    pub filter: Option<Record>,
    /// Shapes in the world.
    pub shapes: Vec<ShapeRecord>,
    /// Object definitions: name -> (shapes, where defined).
    pub objects: HashMap<String, (Vec<ShapeRecord>, Loc)>,
    /// Object instances.
    pub instances: Vec<InstanceRecord>,
    /// Anonymous materials (`Material`).
    pub materials: Vec<Record>,
    /// `MakeNamedMaterial`s.
    pub named_materials: HashMap<String, Record>,
    /// `Texture`s by kind and name.
    pub textures: HashMap<(TextureKind, String), TextureRecord>,
    /// `LightSource`s.
    pub lights: Vec<LightRecord>,
    /// Warnings collected while parsing.
    pub warnings: Vec<Diagnostic>,
    /// Where `WorldBegin` is, if present.
    pub world_begin: Option<Loc>,
}

/// Parameter defaults set by `Attribute "target" ...`.
#[derive(Clone, Debug, Default)]
struct AttributeDefaults {
    shape: ParamList,
    light: ParamList,
    material: ParamList,
    medium: ParamList,
    texture: ParamList,
}

/// pbrt's graphics state (what `AttributeBegin` saves).
#[derive(Clone, Debug)]
struct GraphicsState {
    ctm: Transform,
    reverse_orientation: bool,
    material: MaterialRef,
    area_light: Option<Record>,
    defaults: AttributeDefaults,
    /// `ActiveTransform`: which of the start / end transforms the transform directives change.
    active_start: bool,
    active_end: bool,
}

impl Default for GraphicsState {
    fn default() -> Self {
        Self {
            ctm: Transform::IDENTITY,
            reverse_orientation: false,
            material: MaterialRef::Default,
            area_light: None,
            defaults: AttributeDefaults::default(),
            active_start: true,
            active_end: true,
        }
    }
}

/// What pushed a saved graphics state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Block {
    Attribute,
    Transform,
    Object,
    Import,
}

/// Parses the scene file `path` (and everything it includes).
pub fn parse_file(path: &Path) -> Result<ParsedScene, SceneError> {
    let bytes = std::fs::read(path).map_err(|e| SceneError::new(path, None, format!("cannot read scene file: {e}")))?;
    parse_bytes(&bytes, path)
}

/// Parses scene text as if it were the file `path` (used for messages and for resolving
/// relative file names).
pub fn parse_bytes(bytes: &[u8], path: &Path) -> Result<ParsedScene, SceneError> {
    let mut p = Parser {
        scene: ParsedScene::default(),
        gs: GraphicsState::default(),
        stack: Vec::new(),
        named: HashMap::new(),
        object: None,
        base_dir: path.parent().map(Path::to_path_buf).unwrap_or_default(),
        depth: 0,
        motion_warned: false,
    };
    p.parse(bytes, Arc::from(path))?;
    if let Some((_, loc, _)) = p.stack.last() {
        p.scene.warnings.push(loc.diag("AttributeBegin (or ObjectBegin) without a matching end at the end of the file"));
    }
    Ok(p.scene)
}

struct Parser {
    scene: ParsedScene,
    gs: GraphicsState,
    stack: Vec<(GraphicsState, Loc, Block)>,
    named: HashMap<String, Transform>,
    /// The object being defined: name, where, its shapes.
    object: Option<(String, Loc, Vec<ShapeRecord>)>,
    /// The main file's folder: pbrt-v4 resolves relative names against it.
    base_dir: PathBuf,
    depth: usize,
    motion_warned: bool,
}

/// The result of reading a number token.
fn parse_number(tok: &Token, t: &Tokenizer) -> Result<f64, SceneError> {
    match &tok.kind {
        TokenKind::Word(w) => match w.parse::<f64>() {
            Ok(v) if v.is_finite() && !w.eq_ignore_ascii_case("inf") && !w.eq_ignore_ascii_case("nan") => Ok(v),
            _ => Err(t.error(tok.line, format!("expected a number, found {}", tok.describe()))),
        },
        _ => Err(t.error(tok.line, format!("expected a number, found {}", tok.describe()))),
    }
}

impl Parser {
    fn loc(t: &Tokenizer, line: u32) -> Loc {
        Loc { file: t.file().clone(), line }
    }

    fn parse(&mut self, bytes: &[u8], file: Arc<Path>) -> Result<(), SceneError> {
        let mut t = Tokenizer::new(bytes, file);
        while let Some(tok) = t.next()? {
            let TokenKind::Word(name) = &tok.kind else {
                return Err(t.error(tok.line, format!("expected a directive, found {}", tok.describe())));
            };
            let loc = Self::loc(&t, tok.line);
            self.directive(name, loc, &mut t)?;
        }
        Ok(())
    }

    fn require_string(t: &mut Tokenizer, what: &str) -> Result<(String, u32), SceneError> {
        match t.next()? {
            Some(Token { kind: TokenKind::Str(s), line }) => Ok((s, line)),
            Some(other) => Err(t.error(other.line, format!("{what}: expected a quoted string, found {}", other.describe()))),
            None => Err(t.error(t.line(), format!("{what}: expected a quoted string, found the end of the file"))),
        }
    }

    /// `n` numbers, bare or in brackets.
    fn numbers(t: &mut Tokenizer, n: usize, what: &str) -> Result<Vec<f32>, SceneError> {
        let bracketed = matches!(t.peek()?, Some(Token { kind: TokenKind::Open, .. }));
        if bracketed {
            t.next()?;
        }
        let mut out = Vec::with_capacity(n);
        for _ in 0..n {
            let tok = t.next()?.ok_or_else(|| t.error(t.line(), format!("{what}: expected {n} numbers, found the end of the file")))?;
            out.push(parse_number(&tok, t).map_err(|e| t.error(tok.line, format!("{what} takes {n} numbers: {}", e.0.message)))? as f32);
        }
        if bracketed {
            match t.next()? {
                Some(Token { kind: TokenKind::Close, .. }) => {}
                Some(other) => return Err(t.error(other.line, format!("{what}: expected ']' after {n} numbers, found {}", other.describe()))),
                None => return Err(t.error(t.line(), format!("{what}: expected ']', found the end of the file"))),
            }
        }
        Ok(out)
    }

    /// A parameter list: `"type name" value` or `"type name" [values]`, repeated.
    fn params(t: &mut Tokenizer) -> Result<ParamList, SceneError> {
        let mut list = Vec::new();
        while let Some(Token { kind: TokenKind::Str(_), .. }) = t.peek()? {
            let Some(Token { kind: TokenKind::Str(decl), line }) = t.next()? else { unreachable!("peeked a string") };
            let loc = Self::loc(t, line);
            let mut words = decl.split_whitespace();
            let (Some(ty_name), Some(name), None) = (words.next(), words.next(), words.next()) else {
                return Err(loc.err(format!("\"{decl}\": a parameter is declared as \"type name\"")));
            };
            let ty = ParamType::from_name(ty_name).ok_or_else(|| loc.err(format!("\"{decl}\": unknown parameter type '{ty_name}'")))?;
            let mut raw = Vec::new();
            match t.next()? {
                Some(Token { kind: TokenKind::Open, .. }) => loop {
                    match t.next()? {
                        Some(Token { kind: TokenKind::Close, .. }) => break,
                        Some(tok @ Token { kind: TokenKind::Open, .. }) => {
                            return Err(t.error(tok.line, format!("\"{decl}\": unexpected '[' inside a value list")))
                        }
                        Some(tok) => raw.push(tok),
                        None => return Err(loc.err(format!("\"{decl}\": value list not closed with ']' before the end of the file"))),
                    }
                },
                Some(tok @ Token { kind: TokenKind::Word(_) | TokenKind::Str(_), .. }) => raw.push(tok),
                Some(tok) => return Err(t.error(tok.line, format!("\"{decl}\": expected a value, found {}", tok.describe()))),
                None => return Err(loc.err(format!("\"{decl}\": expected a value, found the end of the file"))),
            }
            let values = Self::values(t, ty, &decl, raw)?;
            list.push(Param::new(ty, name.to_string(), values, loc));
        }
        let list = ParamList::new(list);
        list.check_counts()?;
        Ok(list)
    }

    fn values(t: &Tokenizer, ty: ParamType, decl: &str, raw: Vec<Token>) -> Result<Values, SceneError> {
        let bool_of = |tok: &Token| match &tok.kind {
            TokenKind::Word(w) | TokenKind::Str(w) if w == "true" => Ok(true),
            TokenKind::Word(w) | TokenKind::Str(w) if w == "false" => Ok(false),
            _ => Err(t.error(tok.line, format!("\"{decl}\": expected true or false, found {}", tok.describe()))),
        };
        match ty {
            ParamType::Bool => Ok(Values::Bool(raw.iter().map(bool_of).collect::<Result<_, _>>()?)),
            ParamType::String | ParamType::Texture => raw
                .into_iter()
                .map(|tok| match tok.kind {
                    TokenKind::Str(s) => Ok(s),
                    _ => Err(t.error(tok.line, format!("\"{decl}\": expected a quoted string, found {}", tok.describe()))),
                })
                .collect::<Result<_, _>>()
                .map(Values::Str),
            ParamType::Spectrum if raw.iter().any(|tok| matches!(tok.kind, TokenKind::Str(_))) => raw
                .into_iter()
                .map(|tok| match tok.kind {
                    TokenKind::Str(s) => Ok(s),
                    _ => Err(t.error(tok.line, format!("\"{decl}\": mixes strings and numbers"))),
                })
                .collect::<Result<_, _>>()
                .map(Values::Str),
            _ => {
                let nums = raw.iter().map(|tok| parse_number(tok, t)).collect::<Result<Vec<_>, _>>()?;
                if ty == ParamType::Integer {
                    if let Some((i, _)) = nums.iter().enumerate().find(|(_, v)| v.fract() != 0.0 || v.abs() > 2f64.powi(53)) {
                        return Err(t.error(raw[i].line, format!("\"{decl}\": {} is not an integer", raw[i].describe())));
                    }
                }
                Ok(Values::Num(nums))
            }
        }
    }

    /// Applies a transform directive to the CTM (pbrt-v4: `ctm = ctm * t`).
    fn apply(&mut self, t: Transform, loc: &Loc) {
        if self.gs.active_start {
            self.gs.ctm = self.gs.ctm.then(&t);
        }
        if !self.gs.active_end || !self.gs.active_start {
            self.warn_motion(loc);
        }
    }

    fn set_ctm(&mut self, t: Transform, loc: &Loc) {
        if self.gs.active_start {
            self.gs.ctm = t;
        }
        if !self.gs.active_end || !self.gs.active_start {
            self.warn_motion(loc);
        }
    }

    fn warn_motion(&mut self, loc: &Loc) {
        if !self.motion_warned {
            self.motion_warned = true;
            self.scene.warnings.push(loc.diag(
                "ActiveTransform: motion blur is not supported; the scene is rendered with its start transforms",
            ));
        }
    }

    fn need_world(&self, name: &str, loc: &Loc) -> Result<(), SceneError> {
        if self.scene.world_begin.is_none() {
            return Err(loc.err(format!("{name} is only allowed after WorldBegin")));
        }
        Ok(())
    }

    fn need_options(&self, name: &str, loc: &Loc) -> Result<(), SceneError> {
        if let Some(w) = &self.scene.world_begin {
            return Err(loc.err(format!("{name} is only allowed before WorldBegin (line {})", w.line)));
        }
        Ok(())
    }

    fn set_once(slot: &mut Option<Record>, rec: Record, name: &str, warnings: &mut Vec<Diagnostic>) {
        if let Some(prev) = slot {
            warnings.push(rec.loc.diag(format!("{name} given again: replaces the one at line {}", prev.loc.line)));
        }
        *slot = Some(rec);
    }

    fn directive(&mut self, name: &str, loc: Loc, t: &mut Tokenizer) -> Result<(), SceneError> {
        match name {
            "Identity" => self.set_ctm(Transform::IDENTITY, &loc),
            "Translate" => {
                let v = Self::numbers(t, 3, name)?;
                let d = Vec3::new(v[0], v[1], v[2]);
                self.apply(Transform { m: Mat4::from_translation(d), inv: Mat4::from_translation(-d) }, &loc);
            }
            "Scale" => {
                let v = Self::numbers(t, 3, name)?;
                if v.contains(&0.0) {
                    return Err(loc.err("Scale by zero makes the transform singular"));
                }
                let s = Vec3::new(v[0], v[1], v[2]);
                self.apply(Transform { m: Mat4::from_scale(s), inv: Mat4::from_scale(s.recip()) }, &loc);
            }
            "Rotate" => {
                let v = Self::numbers(t, 4, name)?;
                let axis = Vec3::new(v[1], v[2], v[3]);
                let axis = axis.try_normalize().ok_or_else(|| loc.err("Rotate: the axis is zero"))?;
                // pbrt-v4 book, section 3.9.6: rotation by theta about an axis (right-hand rule).
                let m = Mat4::from_axis_angle(axis, v[0].to_radians());
                self.apply(Transform { m, inv: m.transpose() }, &loc);
            }
            "LookAt" => {
                let v = Self::numbers(t, 9, name)?;
                let t = look_at(Vec3::new(v[0], v[1], v[2]), Vec3::new(v[3], v[4], v[5]), Vec3::new(v[6], v[7], v[8]))
                    .ok_or_else(|| loc.err("LookAt: degenerate (eye equals target, or up is parallel to the view direction)"))?;
                self.apply(t, &loc);
            }
            "Transform" | "ConcatTransform" => {
                let v = Self::numbers(t, 16, name)?;
                // pbrt-v4 `Transform(tr)`: the 16 values are the matrix transposed (column-major).
                let m = Mat4::from_cols_slice(&v);
                let tr = Transform::from_matrix(m).ok_or_else(|| loc.err(format!("{name}: the matrix is singular or not finite")))?;
                if name == "Transform" {
                    self.set_ctm(tr, &loc);
                } else {
                    self.apply(tr, &loc);
                }
            }
            "CoordinateSystem" => {
                let (n, _) = Self::require_string(t, name)?;
                self.named.insert(n, self.gs.ctm);
            }
            "CoordSysTransform" => {
                let (n, _) = Self::require_string(t, name)?;
                match self.named.get(&n) {
                    Some(&m) => self.set_ctm(m, &loc),
                    None => return Err(loc.err(format!("CoordSysTransform: no coordinate system named \"{n}\""))),
                }
            }
            "ActiveTransform" => {
                let tok = t.next()?.ok_or_else(|| loc.err("ActiveTransform: expected StartTime, EndTime or All"))?;
                let (s, e) = match &tok.kind {
                    TokenKind::Word(w) if w == "StartTime" => (true, false),
                    TokenKind::Word(w) if w == "EndTime" => (false, true),
                    TokenKind::Word(w) if w == "All" => (true, true),
                    _ => return Err(t.error(tok.line, format!("ActiveTransform: expected StartTime, EndTime or All, found {}", tok.describe()))),
                };
                self.gs.active_start = s;
                self.gs.active_end = e;
            }
            "TransformTimes" => {
                Self::numbers(t, 2, name)?;
            }
            "ReverseOrientation" => self.gs.reverse_orientation = !self.gs.reverse_orientation,
            "Option" => {
                let params = Self::params(t)?;
                params.ignore(&["disablepixeljitter", "disablewavelengthjitter", "seed", "forcediffuse", "pixelstats", "wavefront"]);
                self.scene.warnings.extend(params.unused("Option"));
                self.scene.warnings.push(loc.diag("Option: rendering options are ignored"));
            }
            "ColorSpace" => {
                let (cs, _) = Self::require_string(t, name)?;
                if cs != "srgb" {
                    return Err(loc.err(format!("ColorSpace \"{cs}\": only \"srgb\" is supported (colours are linear sRGB)")));
                }
            }
            "Camera" | "Film" | "Sampler" | "Integrator" | "PixelFilter" | "Accelerator" => {
                self.need_options(name, &loc)?;
                let (ty, _) = Self::require_string(t, name)?;
                let params = Self::params(t)?;
                let rec = Record { ty, params, loc };
                let w = &mut self.scene.warnings;
                match name {
                    "Camera" => {
                        // pbrt-v4 `Camera`: camera from world is the CTM; the "camera"
                        // coordinate system is its inverse.
                        let ctm = self.gs.ctm;
                        self.named.insert("camera".into(), ctm.inverse());
                        if let Some((prev, _)) = &self.scene.camera {
                            w.push(rec.loc.diag(format!("Camera given again: replaces the one at line {}", prev.loc.line)));
                        }
                        self.scene.camera = Some((rec, ctm));
                    }
                    "Film" => Self::set_once(&mut self.scene.film, rec, name, w),
                    "Sampler" => Self::set_once(&mut self.scene.sampler, rec, name, w),
                    "Integrator" => Self::set_once(&mut self.scene.integrator, rec, name, w),
                    "PixelFilter" => Self::set_once(&mut self.scene.filter, rec, name, w),
                    _ => rec.params.ignore(&["maxnodeprims", "splitmethod"]), // Accelerator: no effect on the image
                }
            }
            "MakeNamedMedium" => {
                let (n, _) = Self::require_string(t, name)?;
                Self::params(t)?;
                self.scene.warnings.push(loc.diag(format!("MakeNamedMedium \"{n}\": participating media are not supported, ignored")));
            }
            "MediumInterface" => {
                let (inside, _) = Self::require_string(t, name)?;
                let outside = match t.peek()? {
                    Some(Token { kind: TokenKind::Str(s), .. }) if !s.contains(' ') => {
                        let s = s.clone();
                        t.next()?;
                        s
                    }
                    _ => inside.clone(),
                };
                if !inside.is_empty() || !outside.is_empty() {
                    return Err(loc.err(format!(
                        "MediumInterface \"{inside}\" \"{outside}\": participating media are not supported"
                    )));
                }
            }
            "WorldBegin" => {
                self.need_options(name, &loc)?;
                // pbrt-v4 `WorldBegin`: the CTM is reset and named "world".
                self.gs.ctm = Transform::IDENTITY;
                self.gs.active_start = true;
                self.gs.active_end = true;
                self.named.insert("world".into(), Transform::IDENTITY);
                self.scene.world_begin = Some(loc);
            }
            "WorldEnd" => {} // pbrt-v3; pbrt-v4 ends the world at the end of the file
            "AttributeBegin" | "TransformBegin" => {
                let block = if name == "AttributeBegin" { Block::Attribute } else { Block::Transform };
                self.stack.push((self.gs.clone(), loc, block));
            }
            "AttributeEnd" | "TransformEnd" => {
                let want = if name == "AttributeEnd" { Block::Attribute } else { Block::Transform };
                match self.stack.pop() {
                    Some((saved, _, b)) if b == want => {
                        if want == Block::Transform {
                            self.gs.ctm = saved.ctm;
                        } else {
                            self.gs = saved;
                        }
                    }
                    Some((_, open, b)) => {
                        return Err(loc.err(format!("{name} does not match the {b:?} block opened at line {}", open.line)))
                    }
                    None => self.scene.warnings.push(loc.diag(format!("unmatched {name}, ignored"))),
                }
            }
            "Attribute" => {
                let (target, _) = Self::require_string(t, name)?;
                let params = Self::params(t)?;
                let d = &mut self.gs.defaults;
                match target.as_str() {
                    "shape" => d.shape.merge(params),
                    "light" => d.light.merge(params),
                    "material" => d.material.merge(params),
                    "medium" => d.medium.merge(params),
                    "texture" => d.texture.merge(params),
                    other => {
                        return Err(loc.err(format!(
                            "Attribute \"{other}\": the target must be shape, light, material, medium or texture"
                        )))
                    }
                }
            }
            "Shape" => {
                self.need_world(name, &loc)?;
                let (ty, _) = Self::require_string(t, name)?;
                let params = Self::params(t)?.with_defaults(&self.gs.defaults.shape);
                let rec = ShapeRecord {
                    shape: Record { ty, params, loc },
                    to_world: self.gs.ctm,
                    reverse_orientation: self.gs.reverse_orientation,
                    material: self.gs.material.clone(),
                    area_light: self.gs.area_light.clone(),
                };
                match &mut self.object {
                    Some((_, _, shapes)) => shapes.push(rec),
                    None => self.scene.shapes.push(rec),
                }
            }
            "ObjectBegin" => {
                self.need_world(name, &loc)?;
                let (n, _) = Self::require_string(t, name)?;
                if let Some((open, at, _)) = &self.object {
                    return Err(loc.err(format!("ObjectBegin \"{n}\" inside the definition of \"{open}\" (line {})", at.line)));
                }
                if let Some((_, at)) = self.scene.objects.get(&n) {
                    return Err(loc.err(format!("object \"{n}\" is already defined at {}:{}", at.file.display(), at.line)));
                }
                // pbrt-v4: ObjectBegin implies AttributeBegin.
                self.stack.push((self.gs.clone(), loc.clone(), Block::Object));
                self.object = Some((n, loc, Vec::new()));
            }
            "ObjectEnd" => {
                let Some((n, at, shapes)) = self.object.take() else {
                    return Err(loc.err("ObjectEnd without ObjectBegin"));
                };
                match self.stack.pop() {
                    Some((saved, _, Block::Object)) => self.gs = saved,
                    _ => return Err(loc.err(format!("ObjectEnd: an AttributeBegin inside object \"{n}\" is still open"))),
                }
                self.scene.objects.insert(n, (shapes, at));
            }
            "ObjectInstance" => {
                self.need_world(name, &loc)?;
                let (n, _) = Self::require_string(t, name)?;
                if let Some((open, _, _)) = &self.object {
                    return Err(loc.err(format!("ObjectInstance inside the definition of object \"{open}\"")));
                }
                self.scene.instances.push(InstanceRecord { name: n, to_world: self.gs.ctm, loc });
            }
            "LightSource" => {
                self.need_world(name, &loc)?;
                let (ty, _) = Self::require_string(t, name)?;
                let params = Self::params(t)?.with_defaults(&self.gs.defaults.light);
                self.scene.lights.push(LightRecord { light: Record { ty, params, loc }, to_world: self.gs.ctm });
            }
            "AreaLightSource" => {
                self.need_world(name, &loc)?;
                let (ty, _) = Self::require_string(t, name)?;
                let params = Self::params(t)?.with_defaults(&self.gs.defaults.light);
                self.gs.area_light = Some(Record { ty, params, loc });
            }
            "Material" => {
                self.need_world(name, &loc)?;
                let (ty, _) = Self::require_string(t, name)?;
                let params = Self::params(t)?.with_defaults(&self.gs.defaults.material);
                self.scene.materials.push(Record { ty, params, loc });
                self.gs.material = MaterialRef::Anonymous(self.scene.materials.len() - 1);
            }
            "MakeNamedMaterial" => {
                self.need_world(name, &loc)?;
                let (n, _) = Self::require_string(t, name)?;
                let params = Self::params(t)?.with_defaults(&self.gs.defaults.material);
                let ty = params
                    .string("type")?
                    .map(|(s, _)| s.to_string())
                    .ok_or_else(|| loc.err(format!("MakeNamedMaterial \"{n}\" is missing its \"string type\" parameter")))?;
                if let Some(prev) = self.scene.named_materials.get(&n) {
                    return Err(loc.err(format!("named material \"{n}\" redefined (first defined at line {})", prev.loc.line)));
                }
                self.scene.named_materials.insert(n, Record { ty, params, loc });
            }
            "NamedMaterial" => {
                self.need_world(name, &loc)?;
                let (n, _) = Self::require_string(t, name)?;
                self.gs.material = MaterialRef::Named(n, loc);
            }
            "Texture" => {
                self.need_world(name, &loc)?;
                let (n, _) = Self::require_string(t, name)?;
                let (kind, line) = Self::require_string(t, name)?;
                let kind = match kind.as_str() {
                    "float" => TextureKind::Float,
                    "spectrum" | "color" => TextureKind::Spectrum,
                    other => {
                        return Err(Self::loc(t, line).err(format!("Texture \"{n}\": type \"{other}\" must be \"float\" or \"spectrum\"")))
                    }
                };
                let (class, _) = Self::require_string(t, name)?;
                let params = Self::params(t)?.with_defaults(&self.gs.defaults.texture);
                if let Some(prev) = self.scene.textures.get(&(kind, n.clone())) {
                    return Err(loc.err(format!("texture \"{n}\" redefined (first defined at line {})", prev.texture.loc.line)));
                }
                self.scene.textures.insert((kind, n), TextureRecord { texture: Record { ty: class, params, loc } });
            }
            "Include" | "Import" => {
                let (file, _) = Self::require_string(t, name)?;
                let path = resolve_name(&self.base_dir, &loc, &file);
                if self.depth >= MAX_INCLUDE_DEPTH {
                    return Err(loc.err(format!("{name} \"{file}\": nested more than {MAX_INCLUDE_DEPTH} deep (an include cycle?)")));
                }
                let bytes = std::fs::read(&path).map_err(|e| loc.err(format!("{name} \"{file}\": cannot read {}: {e}", path.display())))?;
                // pbrt-v4 `Import`: the imported file's graphics-state changes stay inside it.
                if name == "Import" {
                    self.stack.push((self.gs.clone(), loc.clone(), Block::Import));
                }
                self.depth += 1;
                let open = self.stack.len();
                let result = self.parse(&bytes, Arc::from(path.as_path()));
                self.depth -= 1;
                result?;
                if name == "Import" {
                    // The state pushed above is on top again unless a block in the file is open.
                    match (self.stack.len() == open).then(|| self.stack.pop()).flatten() {
                        Some((saved, _, _)) => self.gs = saved,
                        None => return Err(loc.err(format!("Import \"{file}\": an AttributeBegin in the file is not closed"))),
                    }
                }
            }
            other => return Err(loc.err(format!("unknown directive '{other}'"))),
        }
        Ok(())
    }
}

/// Resolves a file name written in a scene: relative to the main file's folder (pbrt-v4's
/// search directory), else to the folder of the file that names it.
pub fn resolve_name(base_dir: &Path, loc: &Loc, name: &str) -> PathBuf {
    let p = Path::new(name);
    if p.is_absolute() {
        return p.to_path_buf();
    }
    let main = base_dir.join(p);
    if main.exists() {
        return main;
    }
    let own = loc.file.parent().map(|d| d.join(p));
    match own {
        Some(o) if o.exists() => o,
        _ => main,
    }
}

/// pbrt-v4 `LookAt` (book, section 3.9.8): world-from-camera has the columns right =
/// normalize(normalize(up) x dir), newUp = dir x right, dir, and the eye; the directive applies
/// its inverse (camera from world).
pub fn look_at(eye: Vec3, target: Vec3, up: Vec3) -> Option<Transform> {
    let dir = (target - eye).try_normalize()?;
    let right = up.try_normalize()?.cross(dir).try_normalize()?;
    let new_up = dir.cross(right);
    let world_from_camera = Mat4::from_cols(right.extend(0.0), new_up.extend(0.0), dir.extend(0.0), eye.extend(1.0));
    let inv = world_from_camera.inverse();
    (inv.is_finite() && world_from_camera.is_finite()).then_some(Transform { m: inv, inv: world_from_camera })
}
