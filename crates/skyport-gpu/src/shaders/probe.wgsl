// Kernels that expose the shaders' sampling routines to tests (tests/sampling.rs): each
// reads its inputs from `probe_in` and writes what the routine returned to `probe_out`,
// raw bits, so that the CPU can compare them with its own routines.

@group(0) @binding(15) var<storage, read> probe_in: array<vec4<f32>>;
@group(0) @binding(16) var<storage, read_write> probe_out: array<vec4<u32>>;

// Whether invocation i has its two inputs and its two outputs.
fn has_pair(i: u32) -> bool {
    return 2u * i + 1u < arrayLength(&probe_in) && 2u * i + 1u < arrayLength(&probe_out);
}

// Per invocation i, the sampler of pixel (i % 61, i / 61), sample index i * 7 + 3 draws
// next_1d, next_2d, next_u64, next_1d, next_2d: seven words in two outputs.
@compute @workgroup_size(64)
fn probe_sampler(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if 2u * i + 1u >= arrayLength(&probe_out) {
        return;
    }
    var s = sampler_new(globals.seed.w, globals.seed.xy, i % 61u, i / 61u, i * 7u + 3u);
    let a = next_1d(&s);
    let b = next_2d(&s);
    let c = next_u64(&s);
    let d = next_1d(&s);
    let e = next_2d(&s);
    probe_out[2u * i] = vec4<u32>(bitcast<u32>(a), bitcast<u32>(b.x), bitcast<u32>(b.y), c.x);
    probe_out[2u * i + 1u] = vec4<u32>(c.y, bitcast<u32>(d), bitcast<u32>(e.x), bitcast<u32>(e.y));
}

// Per input (shading point xyz, u_select in w) and the next input's xy (u): the dome
// strategy's sample there (direction, pdf) and the pdf of that direction evaluated anew.
@compute @workgroup_size(64)
fn probe_dome(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if !has_pair(i) {
        return;
    }
    let a = probe_in[2u * i];
    let u = probe_in[2u * i + 1u].xy;
    let m = point_mixture(a.xyz);
    let s = mixture_sample(m, a.xyz, a.w, u);
    let pdf = mixture_pdf(m, a.xyz, s.d);
    probe_out[2u * i] = vec4<u32>(bitcast<u32>(s.d.x), bitcast<u32>(s.d.y), bitcast<u32>(s.d.z), bitcast<u32>(s.pdf));
    probe_out[2u * i + 1u] = vec4<u32>(bitcast<u32>(pdf), 0u, 0u, 0u);
}

// Per input direction (xyz): the strategy's pdf at the point of the first input (its xyz).
@compute @workgroup_size(64)
fn probe_dome_pdf(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x + 1u;
    if i >= arrayLength(&probe_in) || i >= arrayLength(&probe_out) {
        return;
    }
    let p = probe_in[0].xyz;
    let m = point_mixture(p);
    probe_out[i] = vec4<u32>(bitcast<u32>(mixture_pdf(m, p, probe_in[i].xyz)), 0u, 0u, 0u);
}

// Per input (wo xyz, material index bits in w) and the next input's xy (u): the BSDF's
// sample at uv (0.5, 0.5) (wi, pdf; weight and delta in the second output) and its pdf
// evaluated anew.
@compute @workgroup_size(64)
fn probe_bsdf(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if !has_pair(i) {
        return;
    }
    let a = probe_in[2u * i];
    let u = probe_in[2u * i + 1u].xy;
    let m = materials[bitcast<u32>(a.w)];
    let uv = vec2<f32>(0.5, 0.5);
    let s = bsdf_sample(m, uv, a.xyz, probe_in[2u * i + 1u].z, u);
    var pdf = 0.0;
    if s.valid {
        pdf = bsdf_eval(m, uv, a.xyz, s.wi).w;
    }
    let pdf_out = select(0.0, s.pdf, s.valid);
    probe_out[2u * i] = vec4<u32>(bitcast<u32>(s.wi.x), bitcast<u32>(s.wi.y), bitcast<u32>(s.wi.z), bitcast<u32>(pdf_out));
    probe_out[2u * i + 1u] = vec4<u32>(bitcast<u32>(pdf), select(0u, 1u, s.delta), 0u, 0u);
}

// Per input ray (origin xyz; the next input's xyz: direction): the closest hit's distance,
// its shading normal and the first tangent of its shading frame.
@compute @workgroup_size(64)
fn probe_hit(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if !has_pair(i) {
        return;
    }
    let o = probe_in[2u * i].xyz;
    let d = probe_in[2u * i + 1u].xyz;
    let h = trace(o, d, 3.4e38, vec2<u32>(0u, 0u), false);
    if h.tri == NO_HIT {
        probe_out[2u * i] = vec4<u32>(bitcast<u32>(-1.0), 0u, 0u, 0u);
        probe_out[2u * i + 1u] = vec4<u32>(0u);
        return;
    }
    let si = interaction(o, d, h);
    let f = shading_frame(si);
    probe_out[2u * i] = vec4<u32>(bitcast<u32>(h.t), bitcast<u32>(si.ns.x), bitcast<u32>(si.ns.y), bitcast<u32>(si.ns.z));
    probe_out[2u * i + 1u] = vec4<u32>(bitcast<u32>(f[0].x), bitcast<u32>(f[0].y), bitcast<u32>(f[0].z), 0u);
}
