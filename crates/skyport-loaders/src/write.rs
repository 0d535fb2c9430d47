//! Writing portals for other renderers' scene files: Mitsuba 3 `<emitter type="portal">`
//! blocks (a file a scene can `<include>`) and pbrt-v4 `"point3 portal"` lists. Both read
//! back through this crate's loaders as the same rectangles.

use std::fmt::Write as _;

use skyport::glam::{Mat3, Vec3};

/// A portal to write: its corners counter-clockwise seen from inside (normal into the room)
/// and a name.
#[derive(Clone, Debug, PartialEq)]
pub struct NamedPortal {
    /// Name (an XML id, a comment in pbrt).
    pub name: String,
    /// Corners `p0..p3`, `(p1 - p0) x (p3 - p0)` pointing into the room.
    pub corners: [Vec3; 4],
}

/// A number as written: shortest round-trip form of the f32.
fn num(x: f32) -> String {
    if x == 0.0 {
        "0".into()
    } else {
        format!("{x}")
    }
}

fn point(p: Vec3) -> String {
    format!("{} {} {}", num(p.x), num(p.y), num(p.z))
}

/// A Mitsuba 3 scene of `portal` emitters (version 3.0.0): each `to_world` maps the local
/// [-1, 1]^2 square onto the rectangle, local +Z onto the inward normal (the convention of
/// Mitsuba 3's portal emitter, which this crate's Mitsuba loader reads). `comment` goes into
/// the file's header.
pub fn mitsuba_portals(portals: &[NamedPortal], comment: &str) -> String {
    let mut out = String::from("<?xml version=\"1.0\" encoding=\"utf-8\"?>\n<!--\n");
    for line in comment.lines() {
        let _ = writeln!(out, "  {}", line.replace("--", "- -"));
    }
    out.push_str("  Each portal: the [-1,1]^2 square in local XY, normal local +Z (into the room), mapped by\n  to_world (row-major 4x4; columns: half edge p0->p1, half edge p0->p3, unit inward normal, centre).\n-->\n<scene version=\"3.0.0\">\n");
    for p in portals {
        let [p0, p1, p2, p3] = p.corners;
        let (hu, hv) = (0.5 * (p1 - p0), 0.5 * (p3 - p0));
        let n = hu.cross(hv).normalize_or_zero();
        let c = 0.25 * (p0 + p1 + p2 + p3);
        let m = Mat3::from_cols(hu, hv, n);
        let rows = [m.row(0), m.row(1), m.row(2)];
        let values: Vec<String> = rows
            .iter()
            .zip([c.x, c.y, c.z])
            .flat_map(|(r, t)| [r.x, r.y, r.z, t].map(num))
            .chain(["0", "0", "0", "1"].map(String::from))
            .collect();
        let id: String = p.name.chars().map(|ch| if ch.is_ascii_alphanumeric() || ch == '_' || ch == '-' { ch } else { '_' }).collect();
        let _ = writeln!(
            out,
            "    <!-- {}: corners {} | {} | {} | {}; inward normal {} -->",
            p.name,
            point(p0),
            point(p1),
            point(p2),
            point(p3),
            point(n)
        );
        let _ = writeln!(out, "    <emitter type=\"portal\" id=\"portal_{id}\">");
        let _ = writeln!(out, "        <transform name=\"to_world\">\n            <matrix value=\"{}\"/>\n        </transform>", values.join(" "));
        out.push_str("    </emitter>\n");
    }
    out.push_str("</scene>\n");
    out
}

/// pbrt-v4 portal lists, one `"point3 portal"` parameter per portal (pbrt-v4 takes one
/// portal per `LightSource "infinite"`, so each goes into its own copy of the scene's
/// infinite light; this crate's pbrt loader merges such copies into one dome). Corners in
/// pbrt-v4's order, which is counter-clockwise seen from inside. `comment` goes first.
pub fn pbrt_portals(portals: &[NamedPortal], comment: &str) -> String {
    let mut out = String::new();
    for line in comment.lines() {
        let _ = writeln!(out, "# {line}");
    }
    out.push_str("# One list per portal: add each to its own copy of the scene's LightSource \"infinite\" (same map).\n");
    for p in portals {
        let corners: Vec<String> = p.corners.iter().map(|&c| point(c)).collect();
        let _ = writeln!(out, "# {}\n\"point3 portal\" [ {} ]", p.name, corners.join("  "));
    }
    out
}
