// BSDFs in the local shading frame (z = shading normal), each the port of skyport's model of
// the Mitsuba 3 plugin: `diffuse` (Lambert), `conductor` / `roughconductor` (mirror, or
// Cook-Torrance with GGX or Beckmann and visible-normal sampling: Heitz 2018, "Sampling the
// GGX Distribution of Visible Normals"; Jakob 2014 for Beckmann), `dielectric` /
// `roughdielectric` (Walter et al. 2007, "Microfacet Models for Refraction") and
// `thindielectric`, `plastic` / `roughplastic` (a diffuse base under a smooth or rough
// dielectric coating, Mitsuba 3's model), with skyport's two-sided logic: seen from behind, a two-sided
// reflective material is mirrored to the front, a one-sided one is black; dielectrics tell
// inside from outside by the sign of wo.z. Conventions as skyport's `materials` module:
// eval returns f * |cos theta_i|.

const MATERIAL_DIFFUSE: u32 = 0u;
const MATERIAL_CONDUCTOR: u32 = 1u;
const MATERIAL_DIELECTRIC: u32 = 2u;
const MATERIAL_THIN_DIELECTRIC: u32 = 3u;
const MATERIAL_PLASTIC: u32 = 4u;
const MATERIAL_BLEND: u32 = 5u;
const DISTRIBUTION_NONE: u32 = 0u;
const DISTRIBUTION_GGX: u32 = 1u;
const DISTRIBUTION_BECKMANN: u32 = 2u;
const MIN_ALPHA: f32 = 1e-4;

struct BsdfSample {
    wi: vec3<f32>,
    // f * |cos| / pdf (a delta lobe: its weight).
    weight: vec3<f32>,
    pdf: f32,
    delta: bool,
    // Relative index of refraction along wi (1 for reflection).
    eta: f32,
    valid: bool,
}

fn no_sample() -> BsdfSample {
    return BsdfSample(vec3<f32>(0.0), vec3<f32>(0.0), 0.0, false, 1.0, false);
}

fn is_inherently_two_sided(m: Material) -> bool {
    return m.kind == MATERIAL_DIELECTRIC || m.kind == MATERIAL_THIN_DIELECTRIC;
}

fn is_positive_finite(x: f32) -> bool {
    return x > 0.0 && x < 3.4e38;
}

fn has_smooth_component(m: Material) -> bool {
    if m.kind == MATERIAL_BLEND {
        return leaf_has_smooth_component(materials[bitcast<u32>(m.plastic.z)]) || leaf_has_smooth_component(materials[bitcast<u32>(m.plastic.w)]);
    }
    return leaf_has_smooth_component(m);
}

fn leaf_has_smooth_component(m: Material) -> bool {
    if m.kind == MATERIAL_THIN_DIELECTRIC {
        return false;
    }
    return m.kind == MATERIAL_DIFFUSE || m.kind == MATERIAL_PLASTIC || m.distribution != DISTRIBUTION_NONE;
}

fn material_second_texture(m: Material, uv: vec2<f32>) -> vec3<f32> {
    let t = bitcast<u32>(m.texture2.w);
    if t == NO_TEXTURE {
        return m.texture2.xyz;
    }
    return texture_eval(t, uv);
}

// --- Special functions (skyport's special_functions.rs, in f32).
fn erf(x: f32) -> f32 {
    let z = abs(x);
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.26551223 + t * (1.00002368 + t * (0.37409196 + t * (0.09678418 + t * (-0.18628806
        + t * (0.27886807 + t * (-1.13520398 + t * (1.48851587 + t * (-0.82215223 + t * 0.17087277))))))));
    let r = 1.0 - t * exp(poly);
    return select(-r, r, x >= 0.0);
}

fn erfinv(x_in: f32) -> f32 {
    let x = clamp(x_in, -1.0 + F32_EPSILON, 1.0 - F32_EPSILON);
    var w = -log((1.0 - x) * (1.0 + x));
    var p: f32;
    if w < 5.0 {
        w = w - 2.5;
        p = 2.8102264e-8;
        p = 3.4327394e-7 + p * w;
        p = -3.5233877e-6 + p * w;
        p = -4.3915065e-6 + p * w;
        p = 0.00021858087 + p * w;
        p = -0.001253725 + p * w;
        p = -0.0041776816 + p * w;
        p = 0.24664072 + p * w;
        p = 1.5014094 + p * w;
    } else {
        w = sqrt(w) - 3.0;
        p = -0.00020021426;
        p = 0.00010095056 + p * w;
        p = 0.0013493432 + p * w;
        p = -0.0036734284 + p * w;
        p = 0.0057395077 + p * w;
        p = -0.0076224613 + p * w;
        p = 0.0094388705 + p * w;
        p = 1.0016741 + p * w;
        p = 2.8329768 + p * w;
    }
    return p * x;
}

// --- Microfacet distributions (skyport's microfacet.rs), isotropic or not.
fn md_alphas(m: Material) -> vec2<f32> {
    var a = vec2<f32>(m.eta.w, m.k.w);
    a.x = select(1.0, max(a.x, MIN_ALPHA), abs(a.x) < 3.4e38);
    a.y = select(1.0, max(a.y, MIN_ALPHA), abs(a.y) < 3.4e38);
    return a;
}

fn md_d(m: Material, h: vec3<f32>) -> f32 {
    if h.z <= 0.0 {
        return 0.0;
    }
    let a = md_alphas(m);
    let cos2 = h.z * h.z;
    let xy = (h.x / a.x) * (h.x / a.x) + (h.y / a.y) * (h.y / a.y);
    var d: f32;
    if m.distribution == DISTRIBUTION_BECKMANN {
        d = exp(-xy / cos2) / (PI * a.x * a.y * cos2 * cos2);
    } else {
        d = 1.0 / (PI * a.x * a.y * (xy + cos2) * (xy + cos2));
    }
    if d < 3.4e38 && d * h.z > 1e-20 {
        return d;
    }
    return 0.0;
}

fn md_smith_g1(m: Material, v: vec3<f32>, h: vec3<f32>) -> f32 {
    if dot(v, h) * v.z <= 0.0 {
        return 0.0;
    }
    let a = md_alphas(m);
    let xy_alpha_2 = (a.x * v.x) * (a.x * v.x) + (a.y * v.y) * (a.y * v.y);
    if xy_alpha_2 == 0.0 {
        return 1.0;
    }
    let tan_theta_alpha_2 = xy_alpha_2 / (v.z * v.z);
    var g: f32;
    if m.distribution == DISTRIBUTION_BECKMANN {
        let b = 1.0 / sqrt(tan_theta_alpha_2);
        let lambda = 0.5 * (erf(b) - 1.0) + exp(-b * b) / (2.0 * b * sqrt(PI));
        g = 1.0 / (1.0 + max(lambda, 0.0));
    } else {
        g = 2.0 / (1.0 + sqrt(1.0 + tan_theta_alpha_2));
    }
    if g < 3.4e38 {
        return clamp(g, 0.0, 1.0);
    }
    return 0.0;
}

fn md_pdf_normal(m: Material, wo: vec3<f32>, h: vec3<f32>) -> f32 {
    if wo.z <= 0.0 {
        return 0.0;
    }
    return md_smith_g1(m, wo, h) * max(dot(wo, h), 0.0) * md_d(m, h) / wo.z;
}

fn ggx_visible_slope(cos_theta: f32, u: vec2<f32>) -> vec2<f32> {
    var p = sample_concentric_disk(u);
    let s = 0.5 * (1.0 + cos_theta);
    p.y = (1.0 - s) * sqrt(max(1.0 - p.x * p.x, 0.0)) + s * p.y;
    let z = sqrt(max(1.0 - dot(p, p), 0.0));
    let sin_theta = sqrt(max(1.0 - cos_theta * cos_theta, 0.0));
    let norm = 1.0 / (sin_theta * p.y + cos_theta * z);
    return vec2<f32>((cos_theta * p.y - sin_theta * z) * norm, p.x * norm);
}

fn beckmann_visible_slope(cos_theta: f32, u_in: vec2<f32>) -> vec2<f32> {
    let inv_sqrt_pi = 0.5641896;
    let tan_theta = sqrt(max(1.0 - cos_theta * cos_theta, 0.0)) / cos_theta;
    let cot_theta = 1.0 / tan_theta;
    let max_value = erf(cot_theta);
    let u = clamp(u_in, vec2<f32>(1e-6), vec2<f32>(1.0 - 1e-6));
    var x = max_value - (max_value + 1.0) * erf(sqrt(-log(u.x)));
    let target_value = u.x * (1.0 + max_value + inv_sqrt_pi * tan_theta * exp(-cot_theta * cot_theta));
    for (var k = 0; k < 3; k++) {
        let slope = erfinv(x);
        let value = 1.0 + x + inv_sqrt_pi * tan_theta * exp(-slope * slope) - target_value;
        let derivative = 1.0 - slope * tan_theta;
        x -= value / derivative;
    }
    return vec2<f32>(erfinv(x), erfinv(2.0 * u.y - 1.0));
}

// A visible normal for `wo` and its pdf (pdf 0: none).
fn md_sample_normal(m: Material, wo: vec3<f32>, u: vec2<f32>) -> vec4<f32> {
    if wo.z <= 0.0 {
        return vec4<f32>(0.0);
    }
    let a = md_alphas(m);
    let s = vec3<f32>(a.x * wo.x, a.y * wo.y, wo.z);
    let len = length(s);
    if !(len > 0.0) || !(len < 3.4e38) {
        return vec4<f32>(0.0);
    }
    let stretched = s / len;
    let sin2 = stretched.x * stretched.x + stretched.y * stretched.y;
    var cos_phi = 1.0;
    var sin_phi = 0.0;
    if sin2 > 4.0 * F32_EPSILON {
        let inv = 1.0 / sqrt(sin2);
        cos_phi = clamp(stretched.x * inv, -1.0, 1.0);
        sin_phi = clamp(stretched.y * inv, -1.0, 1.0);
    }
    var slope: vec2<f32>;
    if m.distribution == DISTRIBUTION_BECKMANN {
        slope = beckmann_visible_slope(stretched.z, u);
    } else {
        slope = ggx_visible_slope(stretched.z, u);
    }
    let sx = (cos_phi * slope.x - sin_phi * slope.y) * a.x;
    let sy = (sin_phi * slope.x + cos_phi * slope.y) * a.y;
    let n = vec3<f32>(-sx, -sy, 1.0);
    let nl = length(n);
    if !(nl > 0.0) || !(nl < 3.4e38) {
        return vec4<f32>(0.0);
    }
    let h = n / nl;
    let pdf = md_pdf_normal(m, wo, h);
    if h.z > 0.0 && is_positive_finite(pdf) {
        return vec4<f32>(h, pdf);
    }
    return vec4<f32>(0.0);
}

fn half_vector(wo: vec3<f32>, wi: vec3<f32>) -> vec4<f32> {
    let h = wo + wi;
    let len2 = dot(h, h);
    if len2 > 1e-12 && len2 < 3.4e38 {
        return vec4<f32>(h / sqrt(len2), 1.0);
    }
    return vec4<f32>(0.0);
}

fn md_pdf_reflection(m: Material, wo: vec3<f32>, wi: vec3<f32>) -> f32 {
    if wo.z <= 0.0 || wi.z <= 0.0 {
        return 0.0;
    }
    let hv = half_vector(wo, wi);
    if hv.w == 0.0 {
        return 0.0;
    }
    let wo_m = dot(wo, hv.xyz);
    if wo_m <= 0.0 {
        return 0.0;
    }
    let pdf = md_pdf_normal(m, wo, hv.xyz) / (4.0 * wo_m);
    return select(0.0, pdf, pdf < 3.4e38);
}

// --- Fresnel (skyport's fresnel.rs).
fn ratio_or_one(num: f32, den: f32) -> f32 {
    return select(1.0, num / den, den > 0.0);
}

fn fresnel_conductor_1(cos_theta_i: f32, eta: f32, k: f32) -> f32 {
    let cos_i = clamp(cos_theta_i, 0.0, 1.0);
    let cos2 = cos_i * cos_i;
    let sin2 = 1.0 - cos2;
    let sin4 = sin2 * sin2;
    let temp1 = eta * eta - k * k - sin2;
    let a2pb2 = sqrt(max(temp1 * temp1 + 4.0 * k * k * eta * eta, 0.0));
    let a = sqrt(max(0.5 * (a2pb2 + temp1), 0.0));
    let term1 = a2pb2 + cos2;
    let term2 = 2.0 * cos_i * a;
    let rs = ratio_or_one(term1 - term2, term1 + term2);
    let term3 = a2pb2 * cos2 + sin4;
    let term4 = term2 * sin2;
    let rp = rs * ratio_or_one(term3 - term4, term3 + term4);
    let f = 0.5 * (rs + rp);
    return select(0.0, clamp(f, 0.0, 1.0), abs(f) < 3.4e38);
}

fn fresnel_conductor(cos_theta_i: f32, eta: vec3<f32>, k: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(fresnel_conductor_1(cos_theta_i, eta.x, k.x), fresnel_conductor_1(cos_theta_i, eta.y, k.y), fresnel_conductor_1(cos_theta_i, eta.z, k.z));
}

struct DielectricFresnel {
    r: f32,
    cos_theta_t: f32,
    eta_it: f32,
    eta_ti: f32,
}

fn fresnel_dielectric(cos_theta_i: f32, eta: f32) -> DielectricFresnel {
    let outside = cos_theta_i >= 0.0;
    let eta_it = select(1.0 / eta, eta, outside);
    let eta_ti = select(eta, 1.0 / eta, outside);
    let cos_t_sqr = 1.0 - (1.0 - cos_theta_i * cos_theta_i) * eta_ti * eta_ti;
    let cos_i = abs(cos_theta_i);
    let cos_t = sqrt(max(cos_t_sqr, 0.0));
    var r: f32;
    if eta == 1.0 {
        r = 0.0;
    } else if cos_i == 0.0 {
        r = 1.0;
    } else {
        let a_s = (cos_i - eta_it * cos_t) / (cos_i + eta_it * cos_t);
        let a_p = (cos_t - eta_it * cos_i) / (cos_t + eta_it * cos_i);
        r = clamp(0.5 * (a_s * a_s + a_p * a_p), 0.0, 1.0);
    }
    return DielectricFresnel(r, select(cos_t, -cos_t, cos_theta_i >= 0.0), eta_it, eta_ti);
}

// The generalised half vector of a rough dielectric (Walter et al. 2007, eq. 16), as
// skyport's `RoughHalfVector`: m in xyz (w 0: none), and the relative eta, wo.m, wi.m.
struct RoughHalf {
    m: vec3<f32>,
    ok: bool,
    reflect: bool,
    eta: f32,
    wo_m: f32,
    wi_m: f32,
}

fn rough_half(eta_int_ext: f32, wo: vec3<f32>, wi: vec3<f32>) -> RoughHalf {
    var h = RoughHalf(vec3<f32>(0.0), false, false, 1.0, 0.0, 0.0);
    if wo.z == 0.0 || !is_positive_finite(eta_int_ext) {
        return h;
    }
    h.reflect = wo.z * wi.z > 0.0;
    if !h.reflect {
        h.eta = select(1.0 / eta_int_ext, eta_int_ext, wo.z > 0.0);
    }
    let v = wo + wi * h.eta;
    let len = length(v);
    if !(len > 0.0) || !(len < 3.4e38) {
        return h;
    }
    var m = v / len;
    if m.z < 0.0 {
        m = -m;
    }
    h.m = m;
    h.ok = m.z > 0.0;
    h.wo_m = dot(wo, m);
    h.wi_m = dot(wi, m);
    return h;
}

fn rough_half_jacobian(h: RoughHalf) -> f32 {
    if h.reflect {
        return 1.0 / (4.0 * h.wi_m);
    }
    let denom = h.wo_m + h.eta * h.wi_m;
    return h.eta * h.eta * h.wi_m / (denom * denom);
}

fn sign_of(x: f32) -> f32 {
    return select(-1.0, 1.0, x >= 0.0);
}

fn dielectric_eval(m: Material, uv: vec2<f32>, wo: vec3<f32>, wi: vec3<f32>) -> vec4<f32> {
    if m.distribution == DISTRIBUTION_NONE {
        return vec4<f32>(0.0);
    }
    let eta = m.eta.x;
    let h = rough_half(eta, wo, wi);
    if !h.ok {
        return vec4<f32>(0.0);
    }
    let d = md_d(m, h.m);
    if d == 0.0 {
        return vec4<f32>(0.0);
    }
    let g = md_smith_g1(m, wo, h.m) * md_smith_g1(m, wi, h.m);
    let f = fresnel_dielectric(h.wo_m, eta).r;
    var value: vec3<f32>;
    if h.reflect {
        value = material_albedo(m, uv) * (f * d * g / (4.0 * abs(wo.z)));
    } else {
        let denom = h.wo_m + h.eta * h.wi_m;
        value = material_second_texture(m, uv) * abs((1.0 - f) * d * g * h.wo_m * h.wi_m / (wo.z * denom * denom));
    }
    var pdf = 0.0;
    if h.wo_m * wo.z > 0.0 && h.wi_m * wi.z > 0.0 {
        let p_lobe = select(1.0 - f, f, h.reflect);
        let p_m = md_pdf_normal(m, wo * sign_of(wo.z), h.m);
        pdf = p_m * p_lobe * abs(rough_half_jacobian(h));
        pdf = select(0.0, pdf, pdf < 3.4e38);
    }
    return vec4<f32>(value, pdf);
}

fn dielectric_sample(m: Material, uv: vec2<f32>, wo: vec3<f32>, u_lobe: f32, u: vec2<f32>) -> BsdfSample {
    let eta = m.eta.x;
    if !is_positive_finite(eta) {
        return no_sample();
    }
    if m.kind == MATERIAL_THIN_DIELECTRIC {
        let f = fresnel_dielectric(abs(wo.z), eta).r;
        let r = clamp(2.0 * f / (1.0 + f), 0.0, 1.0);
        if u_lobe < r {
            return BsdfSample(vec3<f32>(-wo.x, -wo.y, wo.z), material_albedo(m, uv), r, true, 1.0, true);
        }
        return BsdfSample(-wo, material_second_texture(m, uv), 1.0 - r, true, 1.0, true);
    }
    if m.distribution == DISTRIBUTION_NONE {
        let f = fresnel_dielectric(wo.z, eta);
        if u_lobe < f.r {
            return BsdfSample(vec3<f32>(-wo.x, -wo.y, wo.z), material_albedo(m, uv), f.r, true, 1.0, true);
        }
        let wi = vec3<f32>(-f.eta_ti * wo.x, -f.eta_ti * wo.y, f.cos_theta_t);
        return BsdfSample(wi, material_second_texture(m, uv) * (f.eta_ti * f.eta_ti), 1.0 - f.r, true, f.eta_it, true);
    }
    if wo.z == 0.0 {
        return no_sample();
    }
    let hs = md_sample_normal(m, wo * sign_of(wo.z), u);
    if hs.w == 0.0 {
        return no_sample();
    }
    let mm = hs.xyz;
    let wo_m = dot(wo, mm);
    let f = fresnel_dielectric(wo_m, eta);
    let reflect = u_lobe < f.r;
    var wi: vec3<f32>;
    var weight: vec3<f32>;
    var p_lobe: f32;
    var eta_out = 1.0;
    if reflect {
        wi = 2.0 * wo_m * mm - wo;
        weight = material_albedo(m, uv);
        p_lobe = f.r;
    } else {
        wi = mm * (wo_m * f.eta_ti + f.cos_theta_t) - wo * f.eta_ti;
        weight = material_second_texture(m, uv) * (f.eta_ti * f.eta_ti);
        p_lobe = 1.0 - f.r;
        eta_out = f.eta_it;
    }
    let g1 = md_smith_g1(m, wi, mm);
    if g1 == 0.0 || (wi.z * wo.z > 0.0) != reflect {
        return no_sample();
    }
    let h = RoughHalf(mm, true, reflect, select(f.eta_it, 1.0, reflect), wo_m, dot(wi, mm));
    let pdf = hs.w * p_lobe * abs(rough_half_jacobian(h));
    if !is_positive_finite(pdf) {
        return no_sample();
    }
    return BsdfSample(normalize(wi), weight * g1, pdf, false, eta_out, true);
}

// --- Plastic (skyport's plastic.rs).
fn coating_transmittance(m: Material, cos_theta: f32) -> f32 {
    let table = bitcast<u32>(m.plastic.z);
    if table == NO_TEXTURE {
        return 1.0 - fresnel_dielectric(cos_theta, m.eta.x).r;
    }
    let x = clamp(cos_theta, 0.0, 1.0) * 63.0;
    let i = min(u32(x), 62u);
    let w = x - f32(i);
    return (1.0 - w) * bitcast<f32>(texture_data[table + i]) + w * bitcast<f32>(texture_data[table + i + 1u]);
}

fn plastic_p_spec(m: Material, wo: vec3<f32>) -> f32 {
    let f_o = 1.0 - coating_transmittance(m, wo.z);
    let w = m.plastic.y;
    let ps = f_o * w;
    let pd = (1.0 - f_o) * (1.0 - w);
    return select(f_o, ps / (ps + pd), ps + pd > 0.0);
}

fn plastic_eval_diffuse(m: Material, uv: vec2<f32>, wo: vec3<f32>, wi: vec3<f32>) -> vec3<f32> {
    let t_o = coating_transmittance(m, wo.z);
    let t_i = coating_transmittance(m, wi.z);
    let rho = material_albedo(m, uv);
    let fdr = m.plastic.x;
    var denom = vec3<f32>(1.0 - fdr);
    if m.plastic.w != 0.0 {
        denom = vec3<f32>(1.0) - rho * fdr;
    }
    var diff = rho / max(denom, vec3<f32>(1e-6));
    if !all(abs(diff) < vec3<f32>(3.4e38)) {
        diff = vec3<f32>(0.0);
    }
    let eta = m.eta.x;
    return diff * (t_o * t_i * wi.z * INV_PI / (eta * eta));
}

fn plastic_pdf(m: Material, wo: vec3<f32>, wi: vec3<f32>) -> f32 {
    let p_spec = plastic_p_spec(m, wo);
    let p_diffuse = (1.0 - p_spec) * select(0.0, wi.z * INV_PI, wi.z > 0.0);
    if m.distribution == DISTRIBUTION_NONE {
        return p_diffuse;
    }
    return p_spec * md_pdf_reflection(m, wo, wi) + p_diffuse;
}

fn plastic_eval(m: Material, uv: vec2<f32>, wo: vec3<f32>, wi: vec3<f32>) -> vec4<f32> {
    if wo.z <= 0.0 || wi.z <= 0.0 || !is_positive_finite(m.eta.x) {
        return vec4<f32>(0.0);
    }
    var value = plastic_eval_diffuse(m, uv, wo, wi);
    if m.distribution != DISTRIBUTION_NONE {
        let hv = half_vector(wo, wi);
        if hv.w == 0.0 {
            return vec4<f32>(0.0);
        }
        let h = hv.xyz;
        let d = md_d(m, h);
        if d > 0.0 {
            let f = fresnel_dielectric(dot(wo, h), m.eta.x).r;
            let g = md_smith_g1(m, wo, h) * md_smith_g1(m, wi, h);
            value += material_second_texture(m, uv) * (f * d * g / (4.0 * wo.z));
        }
    }
    return vec4<f32>(value, plastic_pdf(m, wo, wi));
}

fn plastic_sample(m: Material, uv: vec2<f32>, wo: vec3<f32>, u_lobe: f32, u: vec2<f32>) -> BsdfSample {
    if wo.z <= 0.0 || !is_positive_finite(m.eta.x) {
        return no_sample();
    }
    let p_spec = plastic_p_spec(m, wo);
    var wi: vec3<f32>;
    if u_lobe < p_spec {
        if m.distribution == DISTRIBUTION_NONE {
            let f_o = fresnel_dielectric(wo.z, m.eta.x).r;
            return BsdfSample(vec3<f32>(-wo.x, -wo.y, wo.z), material_second_texture(m, uv) * (f_o / p_spec), p_spec, true, 1.0, true);
        }
        let hs = md_sample_normal(m, wo, u);
        if hs.w == 0.0 {
            return no_sample();
        }
        wi = 2.0 * dot(wo, hs.xyz) * hs.xyz - wo;
    } else {
        wi = sample_cosine_hemisphere(u);
    }
    if wi.z <= 0.0 {
        return no_sample();
    }
    let e = plastic_eval(m, uv, wo, wi);
    if !is_positive_finite(e.w) {
        return no_sample();
    }
    return BsdfSample(wi, e.xyz / e.w, e.w, false, 1.0, true);
}

// --- The models, front side (wo.z >= 0 after the two-sided logic) for the reflective ones.
fn model_eval(m: Material, uv: vec2<f32>, wo: vec3<f32>, wi: vec3<f32>) -> vec4<f32> {
    if is_inherently_two_sided(m) {
        if m.kind == MATERIAL_THIN_DIELECTRIC {
            return vec4<f32>(0.0);
        }
        return dielectric_eval(m, uv, wo, wi);
    }
    if m.kind == MATERIAL_PLASTIC {
        return plastic_eval(m, uv, wo, wi);
    }
    if wo.z <= 0.0 || wi.z <= 0.0 {
        return vec4<f32>(0.0);
    }
    if m.kind == MATERIAL_DIFFUSE {
        return vec4<f32>(material_albedo(m, uv) * (wi.z * INV_PI), wi.z * INV_PI);
    }
    if m.distribution == DISTRIBUTION_NONE {
        return vec4<f32>(0.0);
    }
    let hv = half_vector(wo, wi);
    if hv.w == 0.0 {
        return vec4<f32>(0.0);
    }
    let h = hv.xyz;
    let d = md_d(m, h);
    if d == 0.0 {
        return vec4<f32>(0.0);
    }
    let g = md_smith_g1(m, wo, h) * md_smith_g1(m, wi, h);
    let f = fresnel_conductor(dot(wo, h), m.eta.xyz, m.k.xyz);
    return vec4<f32>(material_albedo(m, uv) * f * (d * g / (4.0 * wo.z)), md_pdf_reflection(m, wo, wi));
}

fn model_sample(m: Material, uv: vec2<f32>, wo: vec3<f32>, u_lobe: f32, u: vec2<f32>) -> BsdfSample {
    if is_inherently_two_sided(m) {
        return dielectric_sample(m, uv, wo, u_lobe, u);
    }
    if m.kind == MATERIAL_PLASTIC {
        return plastic_sample(m, uv, wo, u_lobe, u);
    }
    if wo.z <= 0.0 {
        return no_sample();
    }
    if m.kind == MATERIAL_DIFFUSE {
        let wi = sample_cosine_hemisphere(u);
        let pdf = wi.z * INV_PI;
        if wi.z <= 0.0 || !is_positive_finite(pdf) {
            return no_sample();
        }
        return BsdfSample(wi, material_albedo(m, uv), pdf, false, 1.0, true);
    }
    if m.distribution == DISTRIBUTION_NONE {
        let weight = material_albedo(m, uv) * fresnel_conductor(wo.z, m.eta.xyz, m.k.xyz);
        return BsdfSample(vec3<f32>(-wo.x, -wo.y, wo.z), weight, 1.0, true, 1.0, true);
    }
    let hs = md_sample_normal(m, wo, u);
    if hs.w == 0.0 {
        return no_sample();
    }
    let h = hs.xyz;
    let wo_m = dot(wo, h);
    let wi = 2.0 * wo_m * h - wo;
    if wo_m <= 0.0 || wi.z <= 0.0 {
        return no_sample();
    }
    let pdf = hs.w / (4.0 * wo_m);
    if !is_positive_finite(pdf) {
        return no_sample();
    }
    let weight = material_albedo(m, uv) * fresnel_conductor(wo_m, m.eta.xyz, m.k.xyz) * md_smith_g1(m, wi, h);
    return BsdfSample(wi, weight, pdf, false, 1.0, true);
}

// What `eval_at` / `pdf_at` return of a value and pdf: non-finite values and negative
// channels as 0, a pdf that is not positive and finite as 0.
fn clean_eval(v: vec4<f32>) -> vec4<f32> {
    let value = select(vec3<f32>(0.0), max(v.xyz, vec3<f32>(0.0)), all(abs(v.xyz) < vec3<f32>(3.4e38)));
    return vec4<f32>(value, select(0.0, v.w, is_positive_finite(v.w)));
}

// What `sample_at` returns of a sample (its wi mirrored back where `flip`): none unless wi,
// weight and pdf are finite and the pdf positive; negative weights as 0.
fn clean_sample(s_in: BsdfSample, flip: bool) -> BsdfSample {
    var s = s_in;
    if flip {
        s.wi.z = -s.wi.z;
    }
    let ok = all(abs(s.wi) < vec3<f32>(3.4e38)) && all(abs(s.weight) < vec3<f32>(3.4e38)) && is_positive_finite(s.pdf);
    if !ok {
        return no_sample();
    }
    s.weight = max(s.weight, vec3<f32>(0.0));
    return s;
}

// --- The material with its two-sided logic (skyport's `Material::eval_at`, `pdf_at`,
// `sample_at`): f * |cos| in rgb, the pdf in w. A blend (skyport's `Blend`) mixes two leaf
// materials, each with its own two-sided logic, after its own.
fn blend_weight(m: Material, uv: vec2<f32>) -> f32 {
    var w = m.plastic.x;
    let t = bitcast<u32>(m.plastic.y);
    if t != NO_TEXTURE {
        w = texture_eval(t, uv).x;
    }
    return select(0.0, clamp(w, 0.0, 1.0), abs(w) < 3.4e38);
}

fn bsdf_eval(m: Material, uv: vec2<f32>, wo_in: vec3<f32>, wi_in: vec3<f32>) -> vec4<f32> {
    if m.kind != MATERIAL_BLEND {
        return leaf_eval(m, uv, wo_in, wi_in);
    }
    var wo = wo_in;
    var wi = wi_in;
    if wo.z < 0.0 && (m.flags & 1u) != 0u {
        wo.z = -wo.z;
        wi.z = -wi.z;
    }
    let w = blend_weight(m, uv);
    let a = leaf_eval(materials[bitcast<u32>(m.plastic.z)], uv, wo, wi);
    let b = leaf_eval(materials[bitcast<u32>(m.plastic.w)], uv, wo, wi);
    return clean_eval(a * (1.0 - w) + b * w);
}

fn bsdf_sample(m: Material, uv: vec2<f32>, wo_in: vec3<f32>, u_lobe: f32, u: vec2<f32>) -> BsdfSample {
    if m.kind != MATERIAL_BLEND {
        return leaf_sample(m, uv, wo_in, u_lobe, u);
    }
    var wo = wo_in;
    let flip = wo.z < 0.0 && (m.flags & 1u) != 0u;
    if flip {
        wo.z = -wo.z;
    }
    let w = blend_weight(m, uv);
    var chosen: Material;
    var p_choice: f32;
    var u_rest: f32;
    if u_lobe < w {
        chosen = materials[bitcast<u32>(m.plastic.w)];
        p_choice = w;
        u_rest = u_lobe / w;
    } else {
        chosen = materials[bitcast<u32>(m.plastic.z)];
        p_choice = 1.0 - w;
        u_rest = (u_lobe - w) / (1.0 - w);
    }
    var s = leaf_sample(chosen, uv, wo, clamp(u_rest, 0.0, ONE_MINUS_EPSILON), u);
    if !s.valid {
        return s;
    }
    if s.delta {
        s.pdf *= p_choice;
    } else {
        let e = bsdf_eval(m, uv, wo, s.wi);
        if !is_positive_finite(e.w) {
            return no_sample();
        }
        s.weight = e.xyz / e.w;
        s.pdf = e.w;
    }
    return clean_sample(s, flip);
}

fn leaf_eval(m: Material, uv: vec2<f32>, wo_in: vec3<f32>, wi_in: vec3<f32>) -> vec4<f32> {
    var wo = wo_in;
    var wi = wi_in;
    if wo.z < 0.0 && !is_inherently_two_sided(m) {
        if (m.flags & 1u) == 0u {
            return vec4<f32>(0.0);
        }
        wo.z = -wo.z;
        wi.z = -wi.z;
    }
    return clean_eval(model_eval(m, uv, wo, wi));
}

fn leaf_sample(m: Material, uv: vec2<f32>, wo_in: vec3<f32>, u_lobe: f32, u: vec2<f32>) -> BsdfSample {
    var wo = wo_in;
    var flip = false;
    if wo.z < 0.0 && !is_inherently_two_sided(m) {
        if (m.flags & 1u) == 0u {
            return no_sample();
        }
        wo.z = -wo.z;
        flip = true;
    }
    let s = model_sample(m, uv, wo, u_lobe, u);
    if !s.valid {
        return s;
    }
    return clean_sample(s, flip);
}
