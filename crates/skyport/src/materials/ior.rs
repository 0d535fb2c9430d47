//! Named indices of refraction: Mitsuba 3's dielectric list (`ior.h`) and its conductor
//! presets (`data/ior/*.spd`) in linear RGB.

use crate::Rgb;

/// Mitsuba 3's conductor presets as linear-sRGB `(eta, k)`.
///
/// Mitsuba's RGB modes project the measured spectra (pbrt's Luxpop/Palik data, the `.spd`
/// files) onto linear sRGB with the CIE 1931 observer at load time (`ior_from_file` →
/// `spectrum_list_to_srgb`, negative results clamped to 0). The numbers below are that same
/// CIE projection of the same files as tabulated by Tungsten (`ComplexIorData.hpp`, B.
/// Bitterli), with negatives clamped to 0 as Mitsuba does; they agree with Mitsuba's to the
/// precision of the projection's quadrature (not checked bit for bit).
const MITSUBA_CONDUCTORS: &[(&str, [f32; 3], [f32; 3])] = &[
    ("a-C", [2.9441, 2.22715, 1.968167], [0.887433, 0.799322, 0.815286]),
    ("Ag", [0.155265, 0.116723, 0.138381], [4.828343, 3.122246, 2.14695]),
    ("Al", [1.65746, 0.880369, 0.521229], [9.223869, 6.269523, 4.837001]),
    ("AlAs", [3.605102, 3.232937, 2.217561], [0.000667, 0.0, 0.007426]),
    ("AlAs_palik", [3.605102, 3.232937, 2.217561], [0.000667, 0.0, 0.007426]),
    ("AlSb", [0.0, 4.142755, 4.669769], [0.0, 0.093767, 1.300739]),
    ("AlSb_palik", [0.0, 4.142755, 4.669769], [0.0, 0.093767, 1.300739]),
    ("Au", [0.143119, 0.374957, 1.442479], [3.98316, 2.385721, 1.603215]),
    ("Be", [4.185059, 3.18506, 2.784091], [3.83544, 3.010126, 2.869009]),
    ("Be_palik", [4.185059, 3.18506, 2.784091], [3.83544, 3.010126, 2.869009]),
    ("Cr", [4.369683, 2.916702, 1.654701], [5.206434, 4.231365, 3.754947]),
    ("CsI", [2.144903, 1.702316, 1.662419], [0.0, 0.0, 0.0]),
    ("CsI_palik", [2.144903, 1.702316, 1.662419], [0.0, 0.0, 0.0]),
    ("Cu", [0.200438, 0.924033, 1.102212], [3.912949, 2.452848, 2.142188]),
    ("Cu2O", [3.549283, 2.952062, 2.73692], [0.113218, 0.194666, 0.600168]),
    (
        "Cu2O_palik",
        [3.549283, 2.952062, 2.73692],
        [0.113218, 0.194666, 0.600168],
    ),
    ("CuO", [3.245382, 2.449629, 2.197411], [0.520274, 0.570737, 0.717225]),
    (
        "CuO_palik",
        [3.245382, 2.449629, 2.197411],
        [0.520274, 0.570737, 0.717225],
    ),
    (
        "Cu_palik",
        [0.212684, 0.919988, 1.102408],
        [3.921563, 2.457149, 2.136653],
    ),
    ("d-C", [2.711252, 2.318581, 2.228857], [0.0, 0.0, 0.0]),
    ("d-C_palik", [2.711252, 2.318581, 2.228857], [0.0, 0.0, 0.0]),
    ("Hg", [2.398931, 1.440025, 0.909551], [6.327627, 4.371941, 3.42179]),
    ("HgTe", [4.779527, 3.230998, 2.660025], [1.631983, 1.580819, 1.729575]),
    (
        "HgTe_palik",
        [4.779527, 3.230998, 2.660025],
        [1.631983, 1.580819, 1.729575],
    ),
    (
        "Hg_palik",
        [2.398931, 1.440025, 0.909551],
        [6.327627, 4.371941, 3.42179],
    ),
    ("Ir", [3.08641, 2.082194, 1.617887], [5.592151, 4.067176, 3.267261]),
    (
        "Ir_palik",
        [3.08641, 2.082194, 1.617887],
        [5.592151, 4.067176, 3.267261],
    ),
    ("K", [0.064049, 0.04641, 0.038184], [2.104216, 1.348936, 0.913211]),
    ("K_palik", [0.064049, 0.04641, 0.038184], [2.104216, 1.348936, 0.913211]),
    ("Li", [0.265787, 0.19561, 0.22092], [3.540174, 2.311131, 1.668593]),
    ("Li_palik", [0.265787, 0.19561, 0.22092], [3.540174, 2.311131, 1.668593]),
    ("MgO", [2.089589, 1.650722, 1.594876], [0.0, 0.0, 0.0]),
    ("MgO_palik", [2.089589, 1.650722, 1.594876], [0.0, 0.0, 0.0]),
    ("Mo", [4.483701, 3.525458, 2.776077], [4.111131, 3.420872, 3.150603]),
    (
        "Mo_palik",
        [4.483701, 3.525458, 2.776077],
        [4.111131, 3.420872, 3.150603],
    ),
    (
        "Na_palik",
        [0.060267, 0.056141, 0.061991],
        [3.179291, 2.11248, 1.579094],
    ),
    ("Nb", [3.420135, 2.790192, 2.395586], [3.441382, 2.737644, 2.579913]),
    (
        "Nb_palik",
        [3.420135, 2.790192, 2.395586],
        [3.441382, 2.737644, 2.579913],
    ),
    (
        "Ni_palik",
        [2.367275, 1.663358, 1.467055],
        [4.498833, 3.050164, 2.345427],
    ),
    ("Rh", [2.585795, 1.860187, 1.554428], [6.782293, 4.70295, 3.976089]),
    (
        "Rh_palik",
        [2.585795, 1.860187, 1.554428],
        [6.782293, 4.70295, 3.976089],
    ),
    ("Se-e", [5.724272, 4.165399, 4.08161], [0.871375, 1.105285, 1.564779]),
    (
        "Se-e_palik",
        [5.724272, 4.165399, 4.08161],
        [0.871375, 1.105285, 1.564779],
    ),
    ("Se", [4.059261, 2.842695, 2.820758], [0.754379, 0.638515, 0.521587]),
    (
        "Se_palik",
        [4.059261, 2.842695, 2.820758],
        [0.754379, 0.638515, 0.521587],
    ),
    ("SiC", [3.172345, 2.525968, 2.479362], [1e-06, 0.0, 1e-05]),
    ("SiC_palik", [3.172345, 2.525968, 2.479362], [1e-06, 0.0, 1e-05]),
    ("SnTe", [4.525187, 1.981153, 1.281682], [0.0, 0.0, 0.0]),
    ("SnTe_palik", [4.525187, 1.981153, 1.281682], [0.0, 0.0, 0.0]),
    ("Ta", [2.062585, 2.393092, 2.628068], [2.408047, 1.741371, 1.947038]),
    (
        "Ta_palik",
        [2.062585, 2.393092, 2.628068],
        [2.408047, 1.741371, 1.947038],
    ),
    ("Te-e", [7.50904, 4.29646, 2.369873], [5.584208, 4.947623, 3.997515]),
    (
        "Te-e_palik",
        [7.50904, 4.29646, 2.369873],
        [5.584208, 4.947623, 3.997515],
    ),
    ("Te", [7.39084, 4.482103, 2.637071], [3.256141, 3.527391, 3.292168]),
    (
        "Te_palik",
        [7.39084, 4.482103, 2.637071],
        [3.256141, 3.527391, 3.292168],
    ),
    ("ThF4", [1.830719, 1.442227, 1.387649], [0.0, 0.0, 0.0]),
    ("ThF4_palik", [1.830719, 1.442227, 1.387649], [0.0, 0.0, 0.0]),
    ("TiC", [3.700467, 2.837436, 2.582303], [3.265691, 2.351559, 2.172786]),
    (
        "TiC_palik",
        [3.700467, 2.837436, 2.582303],
        [3.265691, 2.351559, 2.172786],
    ),
    ("TiN", [1.648469, 1.150448, 1.37978], [3.36846, 1.943489, 1.102012]),
    (
        "TiN_palik",
        [1.648469, 1.150448, 1.37978],
        [3.36846, 1.943489, 1.102012],
    ),
    ("TiO2-e", [3.106557, 2.513155, 2.582384], [2.9e-05, 0.0, 0.000178]),
    ("TiO2-e_palik", [3.106557, 2.513155, 2.582384], [2.9e-05, 0.0, 0.000178]),
    ("TiO2", [3.45662, 2.801708, 2.905149], [0.000103, 0.0, 0.000636]),
    ("TiO2_palik", [3.45662, 2.801708, 2.905149], [0.000103, 0.0, 0.000636]),
    ("VC", [3.657567, 2.75273, 2.532681], [3.068352, 2.198669, 1.963182]),
    (
        "VC_palik",
        [3.657567, 2.75273, 2.532681],
        [3.068352, 2.198669, 1.963182],
    ),
    ("VN", [2.865601, 2.119182, 1.940077], [3.032326, 2.056108, 1.616293]),
    (
        "VN_palik",
        [2.865601, 2.119182, 1.940077],
        [3.032326, 2.056108, 1.616293],
    ),
    (
        "V_palik",
        [4.277513, 3.513154, 2.761126],
        [3.491184, 2.889358, 3.111697],
    ),
    ("W", [4.370703, 3.300297, 2.998267], [3.500678, 2.604865, 2.273193]),
];

/// Common metals Mitsuba has no preset for (`Fe`, `Pt`, `Ti`): point samples of measured
/// `(n, k)` at 642 / 529 / 464 nm (the 3Delight forum table of metal IORs, also used by
/// Sprout's `metal_presets`). Not a CIE projection, so slightly different in kind from the
/// table above. `Ni` maps to Mitsuba's `Ni_palik`.
const EXTRA_CONDUCTORS: &[(&str, [f32; 3], [f32; 3])] = &[
    ("Fe", [2.9038, 2.8857, 2.6420], [3.0798, 2.9157, 2.8025]),
    ("Pt", [2.35423, 2.06875, 1.88085], [4.1988, 3.6120, 3.2271]),
    ("Ti", [2.18385, 1.8364, 1.72103], [2.9550, 2.5188, 2.3034]),
];

/// Complex index of refraction (eta, k) of a conductor known by Mitsuba's material name
/// (`Au`, `Cu`, `Al`, ...; `none` is a perfect mirror), in linear RGB.
///
/// Names are case-sensitive, as Mitsuba's file lookup is. Besides Mitsuba's presets this knows
/// `Ni` (= `Ni_palik`) and `Fe`, `Pt`, `Ti` (point-sampled, see the module source).
pub fn conductor_ior(name: &str) -> Option<(Rgb, Rgb)> {
    if name == "none" {
        // Mitsuba's `none`: eta = 0, k = 1 gives F = 1 at every angle.
        return Some((Rgb::ZERO, Rgb::ONE));
    }
    let name = if name == "Ni" { "Ni_palik" } else { name };
    MITSUBA_CONDUCTORS
        .iter()
        .chain(EXTRA_CONDUCTORS)
        .find(|(n, _, _)| *n == name)
        .map(|(_, eta, k)| (Rgb::from_array(*eta), Rgb::from_array(*k)))
}

/// Mitsuba 3's `ior_data` (Hecht, *Optics*, 4th ed.; 0–20 °C at ~589 nm).
const DIELECTRICS: &[(&str, f32)] = &[
    ("vacuum", 1.0),
    ("helium", 1.000_036),
    ("hydrogen", 1.000_132),
    ("air", 1.000_277),
    ("carbon dioxide", 1.000_45),
    ("water", 1.3330),
    ("acetone", 1.36),
    ("ethanol", 1.361),
    ("carbon tetrachloride", 1.461),
    ("glycerol", 1.4729),
    ("benzene", 1.501),
    ("silicone oil", 1.520_45),
    ("bromine", 1.661),
    ("water ice", 1.31),
    ("fused quartz", 1.458),
    ("pyrex", 1.470),
    ("acrylic glass", 1.49),
    ("polypropylene", 1.49),
    ("bk7", 1.5046),
    ("sodium chloride", 1.544),
    ("amber", 1.55),
    ("pet", 1.5750),
    ("diamond", 2.419),
];

/// Index of refraction of a dielectric known by Mitsuba's name (`bk7`, `water`, `air`, ...).
///
/// Case-insensitive, like Mitsuba's `lookup_ior`.
pub fn dielectric_ior(name: &str) -> Option<f32> {
    let lower = name.to_ascii_lowercase();
    DIELECTRICS.iter().find(|(n, _)| *n == lower).map(|(_, v)| *v)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn named_conductors() {
        for name in [
            "Au", "Ag", "Al", "Cu", "Cr", "W", "Ni", "Ti", "Pt", "Fe", "Ni_palik", "Cu_palik", "none",
        ] {
            let (eta, k) = conductor_ior(name).unwrap_or_else(|| panic!("{name} missing"));
            assert!(eta.min_element() >= 0.0 && k.min_element() >= 0.0, "{name}");
        }
        let (eta, k) = conductor_ior("Cu").unwrap();
        assert!((eta.x - 0.200_438).abs() < 1e-5 && (k.z - 2.142_188).abs() < 1e-5);
        assert_eq!(conductor_ior("au"), None);
        assert_eq!(conductor_ior("unobtainium"), None);
        // Clamped like Mitsuba: no negative components anywhere.
        assert!(MITSUBA_CONDUCTORS
            .iter()
            .all(|(_, e, k)| e.iter().chain(k).all(|v| *v >= 0.0)));
    }

    #[test]
    fn named_dielectrics() {
        assert_eq!(DIELECTRICS.len(), 23);
        assert_eq!(dielectric_ior("BK7"), Some(1.5046));
        assert_eq!(dielectric_ior("water ice"), Some(1.31));
        assert_eq!(dielectric_ior("diamond"), Some(2.419));
        assert_eq!(dielectric_ior("glass"), None);
    }
}
