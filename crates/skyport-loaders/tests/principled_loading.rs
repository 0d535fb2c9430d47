//! The Mitsuba loader's `principled` and `principledthin`: defaults, Mitsuba's constructor
//! adjustments, and errors and warnings that name the line.

use std::path::PathBuf;

use skyport::materials::{eta_from_specular, Bsdf, Material, Texture};
use skyport::Rgb;
use skyport_loaders::mitsuba::{load_bsdf, LoadedBsdf};

/// Writes `text` to a fresh file and loads it.
fn load(tag: &str, text: &str) -> (PathBuf, Result<LoadedBsdf, skyport::SceneError>) {
    let dir = std::env::temp_dir().join(format!("skyport-principled-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bsdf.xml");
    std::fs::write(&path, text).unwrap();
    let loaded = load_bsdf(&path);
    (path, loaded)
}

fn constant(t: &Texture) -> Rgb {
    match t {
        Texture::Constant(c) => *c,
        Texture::Bitmap(_) => panic!("expected a constant"),
    }
}

fn principled(m: &Material) -> &skyport::materials::Principled {
    match &m.bsdf {
        Bsdf::Principled(p) => p,
        other => panic!("not principled: {other:?}"),
    }
}

#[test]
fn defaults_and_adjustments() {
    let (_, l) = load("defaults", r#"<bsdf version="3.0.0" type="principled"/>"#);
    let l = l.unwrap();
    assert!(l.warnings.is_empty(), "{:?}", l.warnings);
    let p = principled(&l.material);
    assert_eq!(constant(&p.base_color), Rgb::splat(0.5));
    assert_eq!(constant(&p.roughness), Rgb::splat(0.5));
    assert!((p.eta - 1.5).abs() < 1e-5 && !p.has_transmission() && !l.material.two_sided);
    // With transmission, eta 1 and specular 0 are moved off the index-matched interface.
    let (_, l) = load("eta1", r#"<bsdf version="3.0.0" type="principled"><float name="spec_trans" value="0.5"/><float name="eta" value="1"/></bsdf>"#);
    assert_eq!(principled(&l.unwrap().material).eta, 1.001);
    let (_, l) = load("spec0", r#"<bsdf version="3.0.0" type="principled"><float name="spec_trans" value="0.5"/><float name="specular" value="0"/></bsdf>"#);
    assert_eq!(principled(&l.unwrap().material).eta, eta_from_specular(1e-3));
    let (_, l) = load("spec0-opaque", r#"<bsdf version="3.0.0" type="principled"><float name="specular" value="0"/></bsdf>"#);
    assert_eq!(principled(&l.unwrap().material).eta, 1.0);
    // Inside twosided it is two-sided; the thin model is two-sided by itself.
    let (_, l) = load("twosided", r#"<bsdf version="3.0.0" type="twosided"><bsdf type="principled"/></bsdf>"#);
    assert!(l.unwrap().material.two_sided);
    let (_, l) = load("thin", r#"<bsdf version="3.0.0" type="principledthin"><float name="diff_trans" value="1.5"/></bsdf>"#);
    let l = l.unwrap();
    assert!(l.warnings.is_empty() && l.material.has_transmission(), "{:?}", l.warnings);
    match &l.material.bsdf {
        Bsdf::PrincipledThin(t) => {
            assert_eq!(constant(&t.eta), Rgb::splat(1.5));
            assert_eq!(constant(&t.diff_trans), Rgb::splat(1.5));
        }
        other => panic!("{other:?}"),
    }
}

#[test]
fn errors_and_warnings_name_the_line() {
    let text = "<bsdf version=\"3.0.0\" type=\"principled\">\n    <float name=\"eta\" value=\"1.4\"/>\n    <float name=\"specular\" value=\"0.3\"/>\n</bsdf>\n";
    let (path, l) = load("both", text);
    let e = l.expect_err("eta and specular together are an error").0;
    assert_eq!((e.file.as_path(), e.line), (path.as_path(), Some(3)));
    assert!(e.message.contains("either \"eta\" or \"specular\""), "{}", e.message);

    for (tag, body, what) in [
        ("rate", "<float name=\"clearcoat_sampling_rate\" value=\"-1\"/>", "must not be negative"),
        ("negative", "<float name=\"sheen\" value=\"-0.5\"/>", "must not be negative"),
        ("eta0", "<float name=\"eta\" value=\"0\"/>", "must be positive"),
        ("specular-big", "<float name=\"specular\" value=\"13\"/>", "[0, 12.5)"),
    ] {
        let text = format!("<bsdf version=\"3.0.0\" type=\"principled\">\n    {body}\n</bsdf>\n");
        let (_, l) = load(tag, &text);
        let e = l.err().unwrap_or_else(|| panic!("{tag} should not load")).0;
        assert!(e.message.contains(what) && e.line.is_some(), "{tag}: {e:?}");
    }

    let text = "<bsdf version=\"3.0.0\" type=\"principled\">\n    <float name=\"metallic\" value=\"1.5\"/>\n</bsdf>\n";
    let (_, l) = load("clamp", text);
    let w = l.unwrap().warnings;
    assert!(w.len() == 1 && w[0].line == Some(2) && w[0].message.contains("clamped to 1"), "{w:?}");

    let text = "<bsdf version=\"3.0.0\" type=\"principledthin\">\n    <float name=\"diff_trans\" value=\"3\"/>\n    <float name=\"eta\" value=\"-1\"/>\n</bsdf>\n";
    let (_, l) = load("thin-eta", text);
    let e = l.expect_err("negative eta").0;
    assert!(e.message.contains("must not be negative") && e.line == Some(3), "{e:?}");
}
