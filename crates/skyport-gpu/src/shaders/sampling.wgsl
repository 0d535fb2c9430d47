// Next-event estimation's sampling of the dome: the dome's own (uniform sphere, or the env
// map's piecewise-constant distribution), portals by area (p_sigma = p_A |v|^3 / (v . n))
// and by solid angle (Urena, Fajardo, King 2013, Algorithm 1), and their one-sample mixture
// (Veach 1997, sec. 9.2.4). Each function is the port of the portal-sampling / skyport
// routine of the same name, so that its samples and pdf are those the CPU's are.

const TECHNIQUE_DOME: u32 = 0u;
const TECHNIQUE_PORTAL_AREA: u32 = 1u;
const TECHNIQUE_PORTAL_SOLID_ANGLE: u32 = 2u;
const MIN_WELL_CONDITIONED_SOLID_ANGLE: f32 = 1e-3;
const INTERSECT_SLACK_ULPS: f32 = 1.0;
const F32_EPSILON: f32 = 1.1920929e-7;

// A direction with its solid-angle pdf (pdf 0: no sample).
struct DirectionSample {
    d: vec3<f32>,
    pdf: f32,
}

// --- Warps (portal_sampling::warp).
fn sample_uniform_sphere(u: vec2<f32>) -> vec3<f32> {
    let z = 1.0 - 2.0 * u.x;
    let r = sqrt(max(1.0 - z * z, 0.0));
    let phi = 2.0 * PI * u.y;
    return vec3<f32>(r * cos(phi), r * sin(phi), z);
}

fn sample_concentric_disk(u: vec2<f32>) -> vec2<f32> {
    let o = 2.0 * u - vec2<f32>(1.0);
    if o.x == 0.0 && o.y == 0.0 {
        return vec2<f32>(0.0);
    }
    var r: f32;
    var theta: f32;
    if abs(o.x) > abs(o.y) {
        r = o.x;
        theta = 0.25 * PI * (o.y / o.x);
    } else {
        r = o.y;
        theta = 0.5 * PI - 0.25 * PI * (o.x / o.y);
    }
    return r * vec2<f32>(cos(theta), sin(theta));
}

fn sample_cosine_hemisphere(u: vec2<f32>) -> vec3<f32> {
    let d = sample_concentric_disk(u);
    return vec3<f32>(d, max(sqrt(max(1.0 - dot(d, d), 0.0)), 1e-7));
}

// --- The env map (skyport::lights::dome::EnvMap).
fn env_direction_to_uv(d: vec3<f32>) -> vec2<f32> {
    var u = atan2(d.x, -d.z) * (0.5 * INV_PI);
    u = u - floor(u);
    if u >= 1.0 {
        u = 0.0;
    }
    return vec2<f32>(u, acos(clamp(d.y, -1.0, 1.0)) * INV_PI);
}

fn env_uv_to_direction(uv: vec2<f32>) -> vec3<f32> {
    let sin_t = sin(uv.y * PI);
    let cos_t = cos(uv.y * PI);
    let phi = uv.x * 2.0 * PI;
    return vec3<f32>(sin_t * sin(phi), cos_t, -sin_t * cos(phi));
}

fn env_texel(x: i32, y: i32) -> vec3<f32> {
    let i = 4u * (u32(y) * globals.env_size.x + u32(x));
    return vec3<f32>(env_data[i], env_data[i + 1u], env_data[i + 2u]);
}

// Entry `k` of the env map's sampling tables (after its texels).
fn env_cdf(k: u32) -> f32 {
    return env_data[4u * globals.env_size.x * globals.env_size.y + k];
}

fn env_radiance_at(uv: vec2<f32>) -> vec3<f32> {
    let w = i32(globals.env_size.x);
    let h = i32(globals.env_size.y);
    let x = uv.x * f32(w) - 0.5;
    let y = clamp(uv.y * f32(h) - 0.5, 0.0, f32(h - 1));
    let x0 = floor(x);
    let y0 = floor(y);
    let fx = x - x0;
    let fy = y - y0;
    let xa = rem_euclid(i32(x0), w);
    let xb = select(xa + 1, 0, xa + 1 == w);
    let ya = i32(y0);
    let yb = min(ya + 1, h - 1);
    let c = mix(mix(env_texel(xa, ya), env_texel(xb, ya), fx), mix(env_texel(xa, yb), env_texel(xb, yb), fx), fy);
    return c * globals.dome_radiance.w;
}

fn dome_radiance(d: vec3<f32>) -> vec3<f32> {
    if globals.dome.x == 1u {
        return globals.dome_radiance.xyz;
    }
    if globals.dome.x == 2u {
        let local = (globals.env_to_local * vec4<f32>(d, 0.0)).xyz;
        return env_radiance_at(env_direction_to_uv(local));
    }
    return vec3<f32>(0.0);
}

// Largest i in [0, n) with cdf[first + i] <= u (the CDF has n + 1 entries, the last 1).
fn find_interval(first: u32, n: u32, u: f32) -> u32 {
    var lo = 0u;
    var hi = n;
    while hi - lo > 1u {
        let mid = (lo + hi) / 2u;
        if env_cdf(first + mid) <= u {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    return lo;
}

fn env_row_first(row: u32) -> u32 {
    return globals.env_size.w + 1u + row * (globals.env_size.z + 1u);
}

fn env_sample(u_in: vec2<f32>) -> DirectionSample {
    let cw = globals.env_size.z;
    let ch = globals.env_size.w;
    let uy = unit_interval(u_in.y);
    let ux = unit_interval(u_in.x);
    let row = find_interval(0u, ch, uy);
    let row_p = env_cdf(row + 1u) - env_cdf(row);
    let first = env_row_first(row);
    let column = find_interval(first, cw, ux);
    let column_p = env_cdf(first + column + 1u) - env_cdf(first + column);
    if !(row_p > 0.0) || !(column_p > 0.0) {
        return DirectionSample(vec3<f32>(0.0), 0.0);
    }
    let v = (f32(row) + clamp((uy - env_cdf(row)) / row_p, 0.0, ONE_MINUS_EPSILON)) / f32(ch);
    let u = (f32(column) + clamp((ux - env_cdf(first + column)) / column_p, 0.0, ONE_MINUS_EPSILON)) / f32(cw);
    let sin_theta = sin(v * PI);
    if !(sin_theta > 0.0) {
        return DirectionSample(vec3<f32>(0.0), 0.0);
    }
    let d = (globals.env_to_world * vec4<f32>(env_uv_to_direction(vec2<f32>(u, v)), 0.0)).xyz;
    // d omega = 2 pi^2 sin(theta) du dv.
    return DirectionSample(d, row_p * column_p * f32(cw) * f32(ch) / (2.0 * PI * PI * sin_theta));
}

fn env_pdf(d: vec3<f32>) -> f32 {
    let uv = env_direction_to_uv((globals.env_to_local * vec4<f32>(d, 0.0)).xyz);
    let sin_theta = sin(uv.y * PI);
    if !(sin_theta > 0.0) {
        return 0.0;
    }
    let cw = globals.env_size.z;
    let ch = globals.env_size.w;
    let row = min(u32(uv.y * f32(ch)), ch - 1u);
    let column = min(u32(uv.x * f32(cw)), cw - 1u);
    let first = env_row_first(row);
    let p = (env_cdf(row + 1u) - env_cdf(row)) * (env_cdf(first + column + 1u) - env_cdf(first + column));
    return p * f32(cw) * f32(ch) / (2.0 * PI * PI * sin_theta);
}

fn dome_own_sample(u: vec2<f32>) -> DirectionSample {
    if globals.dome.x == 2u {
        return env_sample(u);
    }
    return DirectionSample(sample_uniform_sphere(u), 0.25 * INV_PI);
}

fn dome_own_pdf(d: vec3<f32>) -> f32 {
    if globals.dome.x == 2u {
        return env_pdf(d);
    }
    return 0.25 * INV_PI;
}

// --- Portals (portal_sampling::Portal, PortalView, SphericalRectangle, PortalViews).
struct PortalView {
    height: f32,
    // The portal in the shading point's frame (LocalRectangle): x0, x1, y0, y1; z0.
    x: vec2<f32>,
    y: vec2<f32>,
    z0: f32,
    solid_angle: f32,
    // Selection weight (0: the portal plays no part).
    weight: f32,
}

fn local_solid_angle(v: PortalView, lengths: vec2<f32>) -> f32 {
    let scale = 1.0 / max(max(max(abs(v.x.x), abs(v.x.y)), max(abs(v.y.x), abs(v.y.y))), abs(v.z0));
    let x0 = v.x.x * scale;
    let x1 = v.x.y * scale;
    let y0 = v.y.x * scale;
    let y1 = v.y.y * scale;
    let z0 = v.z0 * scale;
    let v00 = vec3<f32>(x0, y0, z0);
    let v10 = vec3<f32>(x1, y0, z0);
    let v11 = vec3<f32>(x1, y1, z0);
    let v01 = vec3<f32>(x0, y1, z0);
    let r00 = length(v00);
    let r10 = length(v10);
    let r11 = length(v11);
    let r01 = length(v01);
    // Van Oosterom & Strackee (1983), eq. 8, for the two triangles of the rectangle; their
    // half angles summed as the argument of the product (d1 + i t)(d2 + i t).
    let triple = abs(z0) * (lengths.x * scale) * (lengths.y * scale);
    let d1 = r00 * r10 * r11 + dot(v00, v10) * r11 + dot(v00, v11) * r10 + dot(v10, v11) * r00;
    let d2 = r00 * r11 * r01 + dot(v00, v11) * r01 + dot(v00, v01) * r11 + dot(v11, v01) * r00;
    let half = atan2(triple * (d1 + d2), d1 * d2 - triple * triple);
    return 2.0 * select(half, half + 2.0 * PI, half < 0.0);
}

// Portal::solid_angle_estimate at a point `height` above the portal: the selection weight.
fn solid_angle_estimate(portal: Portal, p: vec3<f32>, height: f32) -> f32 {
    let offset = p - portal.corner.xyz;
    let su = dot(offset, portal.axis_u.xyz);
    let sv = dot(offset, portal.axis_v.xyz);
    let du = max(max(-su, su - portal.axis_u.w), 0.0);
    let dv = max(max(-sv, sv - portal.axis_v.w), 0.0);
    let nearest = sqrt(height * height + du * du + dv * dv);
    let c = portal.corner.xyz + 0.5 * (portal.axis_u.xyz * portal.axis_u.w + portal.axis_v.xyz * portal.axis_v.w) - p;
    let a = portal.axis_u.w * portal.axis_v.w * height / (nearest * dot(c, c));
    let s = sqrt(1.0 + a / PI);
    return 2.0 * a / (s * (1.0 + s));
}

// Portal `i` seen from `p` for a technique (`solid_angle`: whether the view needs it).
fn portal_view(i: u32, p: vec3<f32>, with_solid_angle: bool) -> PortalView {
    let portal = portals[i];
    var view = PortalView(0.0, vec2<f32>(0.0), vec2<f32>(0.0), 0.0, 0.0, 0.0);
    let height = dot(portal.normal.xyz, p - portal.corner.xyz);
    if !(height > portal.corner.w) {
        return view;
    }
    view.height = height;
    if with_solid_angle {
        let offset = portal.corner.xyz - p;
        var z0 = dot(offset, portal.normal.xyz);
        if z0 > 0.0 {
            z0 = -z0;
        }
        let x0 = dot(offset, portal.axis_u.xyz);
        let y0 = dot(offset, portal.axis_v.xyz);
        if !(z0 < 0.0) || !(abs(x0) < 3e38) || !(abs(y0) < 3e38) {
            return view;
        }
        view.x = vec2<f32>(x0, x0 + portal.axis_u.w);
        view.y = vec2<f32>(y0, y0 + portal.axis_v.w);
        view.z0 = z0;
        view.solid_angle = local_solid_angle(view, vec2<f32>(portal.axis_u.w, portal.axis_v.w));
    }
    var weight = 1.0;
    if globals.dome.z == 1u {
        weight = solid_angle_estimate(portal, p, height);
    } else if globals.dome.z == 2u {
        weight = solid_angle_estimate(portal, p, height) * portal.normal.w;
    }
    view.weight = select(0.0, weight, weight > 0.0 && weight < 3e38);
    return view;
}

fn portal_views_need_solid_angle(technique: u32) -> bool {
    return technique == TECHNIQUE_PORTAL_SOLID_ANGLE;
}

fn uses_spherical(technique: u32, view: PortalView) -> bool {
    return technique == TECHNIQUE_PORTAL_SOLID_ANGLE && view.solid_angle >= MIN_WELL_CONDITIONED_SOLID_ANGLE;
}

fn area_pdf(i: u32, height: f32, distance: f32) -> f32 {
    let lengths = vec2<f32>(portals[i].axis_u.w, portals[i].axis_v.w);
    return distance * distance * distance * (1.0 / (lengths.x * lengths.y)) / height;
}

fn clamp_or_low(value: f32, low: f32, high: f32) -> f32 {
    if value != value {
        return low;
    }
    return clamp(value, low, high);
}

// Ureña et al. 2013, Algorithm 1: a point of the rectangle whose direction is uniform in
// its solid angle.
fn spherical_rectangle_sample(i: u32, view: PortalView, u: vec2<f32>) -> vec3<f32> {
    let portal = portals[i];
    let x0 = view.x.x;
    let x1 = view.x.y;
    let y0 = view.y.x;
    let y1 = view.y.y;
    let z0 = view.z0;
    let z = abs(z0);
    let g2 = atan2(z * sqrt(x0 * x0 + y1 * y1 + z0 * z0), x0 * y1);
    let g3 = atan2(z * sqrt(x0 * x0 + y0 * y0 + z0 * z0), -x0 * y0);
    let b0 = -y0 / sqrt(y0 * y0 + z0 * z0);
    let b1 = y1 / sqrt(y1 * y1 + z0 * z0);
    let k = 2.0 * PI - g2 - g3;
    let au = u.x * view.solid_angle + k;
    let fu = (cos(au) * b0 - b1) / sin(au);
    let cu_magnitude = 1.0 / sqrt(fu * fu + b0 * b0);
    let cu = clamp(select(-cu_magnitude, cu_magnitude, fu > 0.0), -1.0, 1.0);
    let xu = clamp_or_low(-(cu * z0) / sqrt((1.0 - cu) * (1.0 + cu)), x0, x1);
    let d = sqrt(xu * xu + z0 * z0);
    let h0 = y0 / sqrt(d * d + y0 * y0);
    let h1 = y1 / sqrt(d * d + y1 * y1);
    let hv = h0 + u.y * (h1 - h0);
    let yv = clamp_or_low(hv * d / sqrt((1.0 - hv) * (1.0 + hv)), y0, y1);
    return portal.corner.xyz + portal.axis_u.xyz * (xu - x0) + portal.axis_v.xyz * (yv - y0);
}

// `Portal::intersect`: the distance along the unit `d` from `origin` to the portal, or -1.
fn portal_intersect(i: u32, origin: vec3<f32>, d: vec3<f32>) -> f32 {
    let portal = portals[i];
    let cosine = dot(d, portal.normal.xyz);
    let offset = origin - portal.corner.xyz;
    let height = dot(offset, portal.normal.xyz);
    let t = height / -cosine;
    if !(cosine < 0.0 && height > 0.0 && t < 3e38) {
        return -1.0;
    }
    let hit = offset + d * t;
    let lu = portal.axis_u.w;
    let lv = portal.axis_v.w;
    let s = dot(hit, portal.axis_u.xyz) / lu;
    let r = dot(hit, portal.axis_v.xyz) / lv;
    let reach = length(offset) + lu + lv;
    let a = abs(origin);
    let c = abs(portal.corner.xyz);
    let magnitude = max(max(max(a.x, a.y), a.z), max(max(c.x, c.y), c.z)) + min(t, reach);
    let slack = INTERSECT_SLACK_ULPS * F32_EPSILON * magnitude / max(-cosine, height / reach);
    let ss = slack / lu;
    let sr = slack / lv;
    if s >= -ss && s <= 1.0 + ss && r >= -sr && r <= 1.0 + sr {
        return t;
    }
    return -1.0;
}

fn portal_view_pdf(i: u32, technique: u32, view: PortalView, origin: vec3<f32>, d: vec3<f32>) -> f32 {
    let t = portal_intersect(i, origin, d);
    if !(t >= 0.0) {
        return 0.0;
    }
    if uses_spherical(technique, view) {
        return 1.0 / view.solid_angle;
    }
    return area_pdf(i, view.height, t);
}

// The sum of the selection weights of the portals at `p` (0: the technique cannot sample).
fn portal_total(technique: u32, p: vec3<f32>) -> f32 {
    let with_solid_angle = portal_views_need_solid_angle(technique);
    var total = 0.0;
    for (var i = 0u; i < globals.dome.y; i++) {
        total += portal_view(i, p, with_solid_angle).weight;
    }
    return select(0.0, total, total > 0.0 && total < 3e38);
}

// `PortalViews::pdf`.
fn portal_technique_pdf(technique: u32, p: vec3<f32>, d: vec3<f32>, total: f32) -> f32 {
    if !(total > 0.0) {
        return 0.0;
    }
    let with_solid_angle = portal_views_need_solid_angle(technique);
    var weighted = 0.0;
    for (var i = 0u; i < globals.dome.y; i++) {
        let view = portal_view(i, p, with_solid_angle);
        if view.weight > 0.0 {
            weighted += view.weight * portal_view_pdf(i, technique, view, p, d);
        }
    }
    return weighted / total;
}

// `PortalViews::sample`: a portal picked with `u_select`, a direction through it with `u`,
// and the combined pdf of that direction over every portal it crosses.
fn portal_technique_sample(technique: u32, p: vec3<f32>, total: f32, u_select: f32, u_in: vec2<f32>) -> DirectionSample {
    if !(total > 0.0) {
        return DirectionSample(vec3<f32>(0.0), 0.0);
    }
    let with_solid_angle = portal_views_need_solid_angle(technique);
    let target_weight = unit_interval(u_select) * total;
    var cumulative = 0.0;
    var chosen = 0xffffffffu;
    for (var i = 0u; i < globals.dome.y; i++) {
        let w = portal_view(i, p, with_solid_angle).weight;
        if w > 0.0 {
            cumulative += w;
            chosen = i;
            if target_weight < cumulative {
                break;
            }
        }
    }
    if chosen == 0xffffffffu {
        return DirectionSample(vec3<f32>(0.0), 0.0);
    }
    let view = portal_view(chosen, p, with_solid_angle);
    let u = vec2<f32>(unit_interval(u_in.x), unit_interval(u_in.y));
    var point: vec3<f32>;
    var pdf: f32;
    if uses_spherical(technique, view) && view.solid_angle < 3e38 {
        point = spherical_rectangle_sample(chosen, view, u);
        pdf = 1.0 / view.solid_angle;
    } else {
        let portal = portals[chosen];
        point = portal.corner.xyz + portal.axis_u.xyz * (portal.axis_u.w * u.x) + portal.axis_v.xyz * (portal.axis_v.w * u.y);
        pdf = area_pdf(chosen, view.height, length(point - p));
    }
    let d = normalize(point - p);
    var weighted = view.weight * pdf;
    for (var i = 0u; i < globals.dome.y; i++) {
        if i != chosen {
            let other = portal_view(i, p, with_solid_angle);
            if other.weight > 0.0 {
                weighted += other.weight * portal_view_pdf(i, technique, other, p, d);
            }
        }
    }
    return DirectionSample(d, weighted / total);
}

// --- The mixture of the strategy's techniques at a shading point (skyport's
// `DomeSampling::update`): each technique's probability where it can sample there,
// renormalised; the dome's own sampling where none can.
struct PointMixture {
    // Probabilities of dome, portal area, portal solid angle.
    w: vec3<f32>,
    // Selection totals of the two portal techniques.
    totals: vec2<f32>,
    dome_only: bool,
}

fn point_mixture(p: vec3<f32>) -> PointMixture {
    var m = PointMixture(vec3<f32>(0.0), vec2<f32>(0.0), true);
    let weights = globals.weights.xyz;
    if weights.x == 1.0 {
        return m;
    }
    if weights.y > 0.0 {
        m.totals.x = portal_total(TECHNIQUE_PORTAL_AREA, p);
    }
    if weights.z > 0.0 {
        m.totals.y = portal_total(TECHNIQUE_PORTAL_SOLID_ANGLE, p);
    }
    m.w = vec3<f32>(weights.x, select(0.0, weights.y, m.totals.x > 0.0), select(0.0, weights.z, m.totals.y > 0.0));
    let total = m.w.x + m.w.y + m.w.z;
    if total > 0.0 {
        m.w = m.w / total;
        m.dome_only = m.w.x == 1.0;
    } else {
        m.w = vec3<f32>(1.0, 0.0, 0.0);
        m.dome_only = true;
    }
    return m;
}

fn member_pdf(m: PointMixture, k: u32, p: vec3<f32>, d: vec3<f32>) -> f32 {
    if k == 0u {
        return dome_own_pdf(d);
    }
    if k == 1u {
        return portal_technique_pdf(TECHNIQUE_PORTAL_AREA, p, d, m.totals.x);
    }
    return portal_technique_pdf(TECHNIQUE_PORTAL_SOLID_ANGLE, p, d, m.totals.y);
}

fn mixture_pdf(m: PointMixture, p: vec3<f32>, d: vec3<f32>) -> f32 {
    if m.dome_only {
        return dome_own_pdf(d);
    }
    var pdf = 0.0;
    for (var k = 0u; k < 3u; k++) {
        if m.w[k] > 0.0 {
            pdf += m.w[k] * member_pdf(m, k, p, d);
        }
    }
    return pdf;
}

// `DomeSampling::sample_at`: a technique picked by `u_select` (the rest of it picks the
// portal), a direction from it, the mixture's pdf of that direction.
fn mixture_sample(m: PointMixture, p: vec3<f32>, u_select: f32, u: vec2<f32>) -> DirectionSample {
    if m.dome_only {
        return dome_own_sample(u);
    }
    var start = 0.0;
    var chosen = 0u;
    var chosen_start = 0.0;
    for (var k = 0u; k < 3u; k++) {
        let w = m.w[k];
        if w > 0.0 {
            chosen = k;
            chosen_start = start;
            if u_select < start + w {
                break;
            }
            start += w;
        }
    }
    let w = m.w[chosen];
    let u_rest = clamp((u_select - chosen_start) / w, 0.0, ONE_MINUS_EPSILON);
    var s: DirectionSample;
    if chosen == 0u {
        s = dome_own_sample(u);
    } else if chosen == 1u {
        s = portal_technique_sample(TECHNIQUE_PORTAL_AREA, p, m.totals.x, u_rest, u);
    } else {
        s = portal_technique_sample(TECHNIQUE_PORTAL_SOLID_ANGLE, p, m.totals.y, u_rest, u);
    }
    if !(s.pdf > 0.0) || w == 1.0 {
        return s;
    }
    var pdf = w * s.pdf;
    for (var k = 0u; k < 3u; k++) {
        if k != chosen && m.w[k] > 0.0 {
            pdf += m.w[k] * member_pdf(m, k, p, s.d);
        }
    }
    return DirectionSample(s.d, pdf);
}
