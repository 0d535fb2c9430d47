//! Reading Mitsuba XML files into an owned element tree: `<include>` expanded (relative to
//! the including file, cycles refused), `<default>` and `$param` substituted, and each file
//! upgraded by its own `version`: files older than 2.0 get Mitsuba 3's renames (camelCase
//! parameter names to snake_case, `lookAt` to `lookat`).

use std::collections::{HashMap, HashSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

use skyport::{Diagnostic, SceneError};

/// One XML element, after includes and substitution.
#[derive(Debug)]
pub(super) struct Elem {
    /// Tag name (`bsdf`, `float`, ...).
    pub tag: String,
    /// Attributes in document order, `$params` substituted and names upgraded.
    pub attrs: Vec<(String, String)>,
    /// Child elements.
    pub children: Vec<Elem>,
    /// The file the element is written in.
    pub file: Arc<PathBuf>,
    /// 1-based line of the element's start tag.
    pub line: u32,
    /// The file is older than Mitsuba 2 (0.6 dialect; names already upgraded).
    pub legacy: bool,
}

impl Elem {
    pub fn attr(&self, name: &str) -> Option<&str> {
        self.attrs.iter().find(|(k, _)| k == name).map(|(_, v)| v.as_str())
    }

    pub fn req_attr(&self, name: &str) -> Result<&str, SceneError> {
        self.attr(name)
            .ok_or_else(|| self.err(format!("<{}> is missing the required attribute \"{name}\"", self.tag)))
    }

    /// `<tag type="...">` or `<tag>`, for messages.
    pub fn describe(&self) -> String {
        match self.attr("type") {
            Some(t) => format!("<{} type=\"{t}\">", self.tag),
            None => format!("<{}>", self.tag),
        }
    }

    pub fn err(&self, msg: impl Into<String>) -> SceneError {
        SceneError::new(self.file.as_path(), Some(self.line), msg)
    }

    pub fn diag(&self, msg: impl Into<String>) -> Diagnostic {
        Diagnostic::new(self.file.as_path(), Some(self.line), msg)
    }

    /// The directory relative file names in this element are resolved against.
    pub fn dir(&self) -> &Path {
        self.file.parent().unwrap_or(Path::new("."))
    }
}

/// Parameter state shared by a scene file and everything it includes.
pub(super) struct ParseContext {
    params: HashMap<String, String>,
    cli: Vec<String>,
    used: HashSet<String>,
    stack: Vec<PathBuf>,
    pub warnings: Vec<Diagnostic>,
}

impl ParseContext {
    pub fn new(cli_defaults: &[(String, String)]) -> Self {
        let mut params = HashMap::new();
        for (k, v) in cli_defaults {
            params.insert(k.clone(), v.clone());
        }
        Self {
            params,
            cli: cli_defaults.iter().map(|(k, _)| k.clone()).collect(),
            used: HashSet::new(),
            stack: Vec::new(),
            warnings: Vec::new(),
        }
    }

    /// Warnings for `-D` parameters the scene never declared nor used.
    pub fn unused_cli_params(&self, scene: &Path) -> Vec<Diagnostic> {
        let mut seen = HashSet::new();
        self.cli
            .iter()
            .filter(|k| !self.used.contains(*k) && seen.insert(k.as_str()))
            .map(|k| Diagnostic::new(scene, None, format!("parameter \"{k}\" given with -D is not used by the scene")))
            .collect()
    }
}

/// Reads `path` (a file with a `<scene>` root) into an element tree.
pub(super) fn parse_scene_file(path: &Path, ctx: &mut ParseContext) -> Result<Elem, SceneError> {
    parse_file(path, ctx, None, "scene")
}

/// Reads `path`, a file whose root is one `<bsdf>` element (as Mitsuba 3's `load_file` takes a
/// single plugin), into a `<scene>` tree holding that element.
pub(super) fn parse_bsdf_file(path: &Path, ctx: &mut ParseContext) -> Result<Elem, SceneError> {
    parse_file(path, ctx, None, "bsdf")
}

/// Reads a file whose root element is `<root_tag>`; a `<bsdf>` root comes back wrapped in a
/// `<scene>` of the same version.
fn parse_file(path: &Path, ctx: &mut ParseContext, included_from: Option<&Elem>, root_tag: &str) -> Result<Elem, SceneError> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        let what = if included_from.is_some() { "included file" } else { "scene file" };
        match included_from {
            Some(inc) => inc.err(format!("cannot read {what} {}: {e}", path.display())),
            None => SceneError::new(path, None, format!("cannot read {what}: {e}")),
        }
    })?;
    let canonical = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
    if ctx.stack.contains(&canonical) {
        let message = format!("include cycle: {} includes itself (directly or indirectly)", path.display());
        return Err(match included_from {
            Some(inc) => inc.err(message),
            None => SceneError::new(path, None, message),
        });
    }
    let options = roxmltree::ParsingOptions { allow_dtd: true, ..Default::default() };
    let doc = roxmltree::Document::parse_with_options(&text, options).map_err(|e| {
        SceneError::new(path, Some(e.pos().row), format!("malformed XML: {e}"))
    })?;
    let lines = LineTable::new(&text);
    let file = Arc::new(path.to_path_buf());
    let root = doc.root_element();
    let root_line = lines.line_of(root.range().start);
    if root.tag_name().name() != root_tag {
        return Err(SceneError::new(
            path,
            Some(root_line),
            format!("root element is <{}>, expected <{root_tag}>", root.tag_name().name()),
        ));
    }
    let version = root.attribute("version").ok_or_else(|| {
        SceneError::new(path, Some(root_line), format!("<{root_tag}> is missing the required attribute \"version\""))
    })?;
    let legacy = parse_major(version)
        .ok_or_else(|| SceneError::new(path, Some(root_line), format!("invalid scene version \"{version}\"")))?
        < 2;

    ctx.stack.push(canonical);
    let mut fc = FileCtx { file: file.clone(), lines: &lines, legacy };
    // A plugin root is converted as the only child of a scene (its own attributes included).
    let children = if root_tag == "scene" { convert_children(root, &mut fc, ctx, true) } else { convert_children(doc.root(), &mut fc, ctx, false) };
    ctx.stack.pop();
    let children = children?;
    Ok(Elem {
        tag: "scene".into(),
        attrs: vec![("version".into(), version.into())],
        children,
        file,
        line: root_line,
        legacy,
    })
}

fn parse_major(version: &str) -> Option<u32> {
    version.trim().split('.').next()?.parse().ok()
}

struct FileCtx<'a> {
    file: Arc<PathBuf>,
    lines: &'a LineTable,
    legacy: bool,
}

fn convert_children(
    node: roxmltree::Node,
    fc: &mut FileCtx,
    ctx: &mut ParseContext,
    top_level: bool,
) -> Result<Vec<Elem>, SceneError> {
    let mut out = Vec::new();
    for child in node.children().filter(|n| n.is_element()) {
        let line = fc.lines.line_of(child.range().start);
        let mut tag = child.tag_name().name().to_string();
        if fc.legacy && tag == "lookAt" {
            tag = "lookat".into();
        }
        let mut attrs = Vec::new();
        for a in child.attributes() {
            let value = substitute(a.value(), ctx).map_err(|msg| SceneError::new(fc.file.as_path(), Some(line), msg))?;
            let value = if fc.legacy && a.name() == "name" && tag != "default" { to_snake_case(&value) } else { value };
            attrs.push((a.name().to_string(), value));
        }
        let elem = Elem { tag, attrs, children: Vec::new(), file: fc.file.clone(), line, legacy: fc.legacy };
        match elem.tag.as_str() {
            "default" => {
                if !top_level {
                    return Err(elem.err("<default> is only allowed directly inside <scene>"));
                }
                let name = elem.req_attr("name")?.to_string();
                let value = elem.req_attr("value")?.to_string();
                if name.is_empty() || !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
                    return Err(elem.err(format!("invalid parameter name \"{name}\" in <default>")));
                }
                if ctx.cli.contains(&name) {
                    ctx.used.insert(name);
                } else {
                    ctx.params.entry(name).or_insert(value);
                }
            }
            "include" => {
                let filename = elem.req_attr("filename")?;
                let target = elem.dir().join(filename);
                let included = parse_file(&target, ctx, Some(&elem), "scene")?;
                out.extend(included.children);
            }
            _ => {
                let mut elem = elem;
                elem.children = convert_children(child, fc, ctx, false)?;
                out.push(elem);
            }
        }
    }
    Ok(out)
}

/// Replaces `$name` by the parameter's value; an undefined name is an error.
fn substitute(value: &str, ctx: &mut ParseContext) -> Result<String, String> {
    if !value.contains('$') {
        return Ok(value.to_string());
    }
    let mut out = String::with_capacity(value.len());
    let mut rest = value;
    while let Some(pos) = rest.find('$') {
        out.push_str(&rest[..pos]);
        let after = &rest[pos + 1..];
        let len = after.find(|c: char| !(c.is_ascii_alphanumeric() || c == '_')).unwrap_or(after.len());
        if len == 0 {
            out.push('$');
            rest = after;
            continue;
        }
        let name = &after[..len];
        match ctx.params.get(name) {
            Some(v) => {
                out.push_str(v);
                ctx.used.insert(name.to_string());
            }
            None => {
                return Err(format!(
                    "undefined parameter \"${name}\" (declare it with <default name=\"{name}\" value=\"...\"/> or pass -D {name}=...)"
                ))
            }
        }
        rest = &after[len..];
    }
    out.push_str(rest);
    Ok(out)
}

/// Mitsuba 3's upgrade of 0.6 names: an underscore before each upper-case letter that follows
/// a lower-case letter or digit, then all lower case (`intIOR` -> `int_ior`, `toWorld` -> `to_world`).
pub(super) fn to_snake_case(name: &str) -> String {
    let mut out = String::with_capacity(name.len() + 4);
    let mut prev_lower = false;
    for c in name.chars() {
        if c.is_ascii_uppercase() {
            if prev_lower {
                out.push('_');
            }
            out.push(c.to_ascii_lowercase());
            prev_lower = false;
        } else {
            out.push(c);
            prev_lower = c.is_ascii_lowercase() || c.is_ascii_digit();
        }
    }
    out
}

/// Byte offset to 1-based line, by binary search over line starts.
struct LineTable {
    starts: Vec<usize>,
}

impl LineTable {
    fn new(text: &str) -> Self {
        let mut starts = vec![0];
        starts.extend(text.bytes().enumerate().filter(|(_, b)| *b == b'\n').map(|(i, _)| i + 1));
        Self { starts }
    }
    fn line_of(&self, offset: usize) -> u32 {
        self.starts.partition_point(|&s| s <= offset) as u32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn snake_case() {
        assert_eq!(to_snake_case("intIOR"), "int_ior");
        assert_eq!(to_snake_case("toWorld"), "to_world");
        assert_eq!(to_snake_case("sampleCount"), "sample_count");
        assert_eq!(to_snake_case("diffuseReflectance"), "diffuse_reflectance");
        assert_eq!(to_snake_case("max_depth"), "max_depth");
        assert_eq!(to_snake_case("kNN"), "k_nn");
    }
}
