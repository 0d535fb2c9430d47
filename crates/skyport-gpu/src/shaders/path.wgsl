// The wavefront path tracer: one path per pixel of the region, advanced one vertex at a time
// by four kernels (extend: the closest hit; shade: emission, next-event estimation's light
// sample and the BSDF's next direction; shadow: the any-hit test of the light sample) after
// `generate` made the camera rays, and `finish` hands the sample's radiance to the host.
// The path's logic is skyport's `PathIntegrator::trace` (integrator/path.rs) step for step,
// drawing the same random numbers in the same order, for the diffuse material.

struct PathState {
    o: vec3<f32>,
    depth: u32,
    d: vec3<f32>,
    // bit 0: alive; bit 1: a previous vertex exists (its data below); bit 2: it was delta.
    flags: u32,
    beta: vec3<f32>,
    eta: f32,
    l: vec3<f32>,
    prev_bsdf_pdf: f32,
    prev_p: vec3<f32>,
    pad0: u32,
    prev_n: vec3<f32>,
    pad1: u32,
    rng: vec4<u32>,
    // u_light, u_light_extra, u_light2.
    u_light: vec4<f32>,
    // xy: mask seed of the shadow ray; zw: mask seed of the path's ray.
    seeds: vec4<u32>,
}

struct ShadowRay {
    o: vec3<f32>,
    // 1: traced by `shadow`.
    pending: u32,
    d: vec3<f32>,
    pad0: u32,
    contribution: vec3<f32>,
    pad1: u32,
    seed: vec4<u32>,
}

@group(0) @binding(10) var<storage, read_write> paths: array<PathState>;
@group(0) @binding(11) var<storage, read_write> shadows: array<ShadowRay>;
@group(0) @binding(12) var<storage, read_write> hits: array<vec4<u32>>;
@group(0) @binding(13) var<storage, read_write> radiance: array<vec4<f32>>;
// 0: paths alive after the last shade; 1: closest-hit rays; 2: shadow rays.
@group(0) @binding(14) var<storage, read_write> counters: array<atomic<u32>, 4>;

const ALIVE: u32 = 1u;
const HAS_PREV: u32 = 2u;
const PREV_DELTA: u32 = 4u;
const WORKGROUP: u32 = 64u;

fn path_index(gid: vec3<u32>, groups: vec3<u32>) -> u32 {
    return gid.x + gid.y * groups.x * WORKGROUP;
}

// Paths of the tile being rendered (one per pixel).
fn pixel_count() -> u32 {
    return globals.tile.y;
}

fn load_sampler(i: u32) -> Sampler {
    return Sampler(globals.seed.w, paths[i].rng);
}

// `PixelFilter::sample_offset`.
fn filter_offset(s: ptr<function, Sampler>) -> vec2<f32> {
    if globals.path.w == 0u {
        return next_2d(s) - vec2<f32>(0.5);
    }
    let stddev = globals.filter_params.x;
    let radius = 4.0 * stddev;
    var offset = vec2<f32>(0.0);
    for (var axis = 0u; axis < 2u; axis++) {
        var v = 0.0;
        for (var k = 0u; k < 32u; k++) {
            let u = next_2d(s);
            let r = sqrt(-2.0 * log(1.0 - u.x));
            let candidate = r * cos(2.0 * PI * u.y) * stddev;
            if abs(candidate) <= radius {
                v = candidate;
                break;
            }
        }
        offset[axis] = v;
    }
    return offset;
}

@compute @workgroup_size(64)
fn generate(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = path_index(gid, groups);
    if i >= pixel_count() {
        return;
    }
    let pixel = globals.tile.x + i;
    let x = globals.region.x + pixel % globals.region.z;
    let y = globals.region.y + pixel / globals.region.z;
    var s = sampler_new(globals.seed.w, globals.seed.xy, x, y, globals.seed.z);
    let pos = vec2<f32>(f32(x) + 0.5, f32(y) + 0.5) + filter_offset(&s);
    let film = globals.camera.zw;
    let local = vec3<f32>((1.0 - 2.0 * pos.x / film.x) * globals.camera.x, (1.0 - 2.0 * pos.y / film.y) * globals.camera.y, 1.0);
    let d = normalize((globals.camera_to_world * vec4<f32>(local, 0.0)).xyz);
    let o = (globals.camera_to_world * vec4<f32>(0.0, 0.0, 0.0, 1.0)).xyz;
    var state: PathState;
    state.o = o;
    state.d = d;
    state.depth = 0u;
    state.flags = select(ALIVE, 0u, globals.path.x == 0u);
    state.beta = vec3<f32>(1.0);
    state.eta = 1.0;
    state.l = vec3<f32>(0.0);
    state.rng = s.state;
    paths[i] = state;
    shadows[i].pending = 0u;
}

@compute @workgroup_size(64)
fn extend(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = path_index(gid, groups);
    if i >= pixel_count() || (paths[i].flags & ALIVE) == 0u {
        return;
    }
    var s = load_sampler(i);
    // Next-event estimation's numbers for the vertex this ray finds, drawn whether or not
    // they are used and before the ray is traced, as the CPU draws them.
    let u_light = next_1d(&s);
    let u_light_extra = next_1d(&s);
    let u_light2 = next_2d(&s);
    let mask_seed = next_u64(&s);
    let hit_seed = next_u64(&s);
    paths[i].u_light = vec4<f32>(u_light, u_light_extra, u_light2);
    paths[i].seeds = vec4<u32>(mask_seed, hit_seed);
    paths[i].rng = s.state;
    atomicAdd(&counters[1], 1u);
    let h = trace(paths[i].o, paths[i].d, 3.4e38, hit_seed, false);
    hits[i] = vec4<u32>(bitcast<u32>(h.t), h.tri, bitcast<u32>(h.b1), bitcast<u32>(h.b2));
}

fn power_heuristic(f: f32, g: f32) -> f32 {
    let f2 = f * f;
    let g2 = g * g;
    if f2 > 3e38 {
        return 1.0;
    }
    if !(f2 + g2 > 0.0) {
        return 0.0;
    }
    return f2 / (f2 + g2);
}

fn to_local(f: mat3x3<f32>, v: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(dot(f[0], v), dot(f[1], v), dot(f[2], v));
}

fn to_world(f: mat3x3<f32>, v: vec3<f32>) -> vec3<f32> {
    return f[0] * v.x + f[1] * v.y + f[2] * v.z;
}

fn same_side_consistent(ng: vec3<f32>, wo_world: vec3<f32>, wi_world: vec3<f32>, wo: vec3<f32>, wi: vec3<f32>) -> bool {
    let geometric_reflection = dot(ng, wo_world) * dot(ng, wi_world) > 0.0;
    let shading_reflection = wo.z * wi.z > 0.0;
    return geometric_reflection == shading_reflection;
}

@compute @workgroup_size(64)
fn shade(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = path_index(gid, groups);
    if i >= pixel_count() || (paths[i].flags & ALIVE) == 0u {
        return;
    }
    var state = paths[i];
    var s = Sampler(globals.seed.w, state.rng);
    let max_depth = globals.path.x;
    let show_emitters = state.depth > 0u || globals.path.z == 0u;
    let hv = hits[i];
    let tri = hv.y;
    state.flags &= ~ALIVE;
    if tri == 0xffffffffu {
        // Escaped: the dome's radiance, weighted against next-event estimation at the
        // previous vertex.
        if globals.dome.x != 0u && show_emitters {
            var weight = 1.0;
            if (state.flags & HAS_PREV) != 0u && (state.flags & PREV_DELTA) == 0u {
                let m = point_mixture(state.prev_p);
                weight = power_heuristic(state.prev_bsdf_pdf, mixture_pdf(m, state.prev_p, state.d));
            }
            state.l += state.beta * dome_radiance(state.d) * weight;
        }
        paths[i] = state;
        return;
    }
    if state.depth + 1u >= max_depth {
        paths[i] = state;
        return;
    }
    let si = interaction(state.o, state.d, Hit(bitcast<f32>(hv.x), tri, bitcast<f32>(hv.z), bitcast<f32>(hv.w)));
    let material = materials[si.material];
    let wo_world = -state.d;
    let frame = shading_frame(si);
    let wo = to_local(frame, wo_world);
    let n = select(si.ng, -si.ng, dot(si.ng, wo_world) < 0.0);

    // Next-event estimation (the dome is the only light), where the material has a smooth
    // component.
    if globals.dome.x != 0u && has_smooth_component(material) {
        let m = point_mixture(si.p);
        let ls = mixture_sample(m, si.p, state.u_light.y, state.u_light.zw);
        if ls.pdf > 0.0 {
            let wi = to_local(frame, ls.d);
            var fe = vec4<f32>(0.0);
            if same_side_consistent(si.ng, wo_world, ls.d, wo, wi) {
                fe = bsdf_eval(material, si.uv, wo, wi);
            }
            let le = dome_radiance(ls.d);
            if any(fe.xyz != vec3<f32>(0.0)) && any(le != vec3<f32>(0.0)) {
                let weight = power_heuristic(ls.pdf, fe.w);
                var sray: ShadowRay;
                sray.o = offset_ray_origin(si.p, si.ng, ls.d);
                sray.d = ls.d;
                sray.pending = 1u;
                sray.contribution = state.beta * fe.xyz * le * (weight / ls.pdf);
                sray.seed = vec4<u32>(state.seeds.xy, 0u, 0u);
                shadows[i] = sray;
            }
        }
    }

    // BSDF sampling.
    let u_lobe = next_1d(&s);
    let u_bsdf = next_2d(&s);
    let bs = bsdf_sample(material, si.uv, wo, u_lobe, u_bsdf);
    if !bs.valid {
        paths[i] = state;
        return;
    }
    let wi_world = to_world(frame, bs.wi);
    if !same_side_consistent(si.ng, wo_world, wi_world, wo, bs.wi) {
        paths[i] = state;
        return;
    }
    state.beta *= bs.weight;
    state.eta *= bs.eta;
    state.prev_p = si.p;
    state.prev_n = n;
    state.prev_bsdf_pdf = bs.pdf;
    state.flags = select(HAS_PREV, HAS_PREV | PREV_DELTA, bs.delta);
    state.o = offset_ray_origin(si.p, si.ng, wi_world);
    state.d = wi_world;
    state.depth += 1u;

    // Russian roulette (Mitsuba 3: survival probability max(beta) * eta^2, at most 0.95).
    let beta_max = max(max(state.beta.x, state.beta.y), state.beta.z);
    if !(beta_max > 0.0) || !(beta_max < 3e38) {
        state.rng = s.state;
        paths[i] = state;
        return;
    }
    let u_rr = next_1d(&s);
    state.rng = s.state;
    if state.depth >= globals.path.y {
        let q = min(beta_max * state.eta * state.eta, 0.95);
        if u_rr >= q {
            paths[i] = state;
            return;
        }
        state.beta /= q;
    }
    state.flags |= ALIVE;
    paths[i] = state;
    atomicAdd(&counters[0], 1u);
}

@compute @workgroup_size(64)
fn shadow(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = path_index(gid, groups);
    if i >= pixel_count() || shadows[i].pending == 0u {
        return;
    }
    let sray = shadows[i];
    shadows[i].pending = 0u;
    atomicAdd(&counters[2], 1u);
    let h = trace(sray.o, sray.d, 3.4e38, sray.seed.xy, true);
    if h.tri == 0xffffffffu {
        paths[i].l += sray.contribution;
    }
}

@compute @workgroup_size(64)
fn finish(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let i = path_index(gid, groups);
    if i >= pixel_count() {
        return;
    }
    radiance[i] = vec4<f32>(paths[i].l, 0.0);
}
