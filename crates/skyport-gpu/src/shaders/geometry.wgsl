// Ray queries: closest hit and any hit through obvhs's compressed wide BVH (CWBVH: Ylitie,
// Karras, Laine 2017, "Efficient Incoherent Ray Traversal on GPUs Through Compressed Wide
// BVHs", algorithms 1 and 2), the nodes uploaded as obvhs lays them out; triangles by
// Moeller-Trumbore (1997), alpha masks by the CPU's hashed coin.

const STACK_SIZE: u32 = 32u;

// An orthonormal frame around unit `n` (Duff et al. 2017), as portal_sampling's
// `Frame::from_normal`: columns s, t, n.
fn frame_from_normal(n: vec3<f32>) -> mat3x3<f32> {
    let sign = select(-1.0, 1.0, n.z >= 0.0);
    let a = -1.0 / (sign + n.z);
    let b = n.x * n.y * a;
    return mat3x3<f32>(vec3<f32>(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x), vec3<f32>(b, sign + n.y * n.y * a, -n.y), n);
}
const BOX_T_MIN: f32 = 0.0001;

struct Hit {
    t: f32,
    // Triangle in BVH order (0xffffffff: none).
    tri: u32,
    b1: f32,
    b2: f32,
}

fn safe_inverse(x: f32) -> f32 {
    if abs(x) < 1e-20 {
        return select(-1e20, 1e20, x >= 0.0);
    }
    return 1.0 / x;
}

fn extract_byte(x: u32, i: u32) -> u32 {
    return (x >> (8u * i)) & 0xffu;
}

// The CWBVH's hit mask of a node's children: per child hit, its bits placed where the
// traversal order of the ray's octant puts them (obvhs `CwBvhNode::intersect_ray`).
fn intersect_node(node: u32, origin: vec3<f32>, dir: vec3<f32>, inv_dir: vec3<f32>, t_max: f32, oct_inv4: u32) -> u32 {
    let n0 = nodes[5u * node];
    let n1 = nodes[5u * node + 1u];
    let n2 = nodes[5u * node + 2u];
    let n3 = nodes[5u * node + 3u];
    let n4 = nodes[5u * node + 4u];
    let p = vec3<f32>(bitcast<f32>(n0.x), bitcast<f32>(n0.y), bitcast<f32>(n0.z));
    let e = vec3<f32>(
        bitcast<f32>((n0.w & 0xffu) << 23u),
        bitcast<f32>(((n0.w >> 8u) & 0xffu) << 23u),
        bitcast<f32>(((n0.w >> 16u) & 0xffu) << 23u),
    );
    let adjusted_inv = e * inv_dir;
    let adjusted_origin = (p - origin) * inv_dir;
    var hit_mask = 0u;
    for (var half = 0u; half < 2u; half++) {
        let meta4 = select(n1.z, n1.w, half == 1u);
        let is_inner4 = (meta4 & (meta4 << 1u)) & 0x10101010u;
        let inner_mask4 = (is_inner4 >> 4u) * 0xffu;
        let bit_index4 = (meta4 ^ (oct_inv4 & inner_mask4)) & 0x1f1f1f1fu;
        let child_bits4 = (meta4 >> 5u) & 0x07070707u;
        let lo_x = select(n2.x, n2.y, half == 1u);
        let hi_x = select(n2.z, n2.w, half == 1u);
        let lo_y = select(n3.x, n3.y, half == 1u);
        let hi_y = select(n3.z, n3.w, half == 1u);
        let lo_z = select(n4.x, n4.y, half == 1u);
        let hi_z = select(n4.z, n4.w, half == 1u);
        for (var j = 0u; j < 4u; j++) {
            let qlo = vec3<f32>(f32(extract_byte(lo_x, j)), f32(extract_byte(lo_y, j)), f32(extract_byte(lo_z, j)));
            let qhi = vec3<f32>(f32(extract_byte(hi_x, j)), f32(extract_byte(hi_y, j)), f32(extract_byte(hi_z, j)));
            let near = select(qlo, qhi, dir < vec3<f32>(0.0));
            let far = select(qhi, qlo, dir < vec3<f32>(0.0));
            let tmin3 = near * adjusted_inv + adjusted_origin;
            let tmax3 = far * adjusted_inv + adjusted_origin;
            let tmin = max(max(max(tmin3.x, tmin3.y), tmin3.z), BOX_T_MIN);
            let tmax = min(min(min(tmax3.x, tmax3.y), tmax3.z), t_max);
            if tmin <= tmax {
                hit_mask |= extract_byte(child_bits4, j) << extract_byte(bit_index4, j);
            }
        }
    }
    return hit_mask;
}

// Moeller-Trumbore: (t, b1, b2) of the ray's crossing of triangle `tri`, t < 0 if none.
fn intersect_triangle(tri: u32, origin: vec3<f32>, dir: vec3<f32>) -> vec3<f32> {
    let p0 = triangles[3u * tri].xyz;
    let e1 = triangles[3u * tri + 1u].xyz - p0;
    let e2 = triangles[3u * tri + 2u].xyz - p0;
    let pv = cross(dir, e2);
    let det = dot(e1, pv);
    if det == 0.0 || !(abs(det) < 1e30) {
        return vec3<f32>(-1.0, 0.0, 0.0);
    }
    let inv_det = 1.0 / det;
    let tv = origin - p0;
    let b1 = dot(tv, pv) * inv_det;
    if b1 < 0.0 || b1 > 1.0 {
        return vec3<f32>(-1.0, 0.0, 0.0);
    }
    let qv = cross(tv, e1);
    let b2 = dot(dir, qv) * inv_det;
    if b2 < 0.0 || b1 + b2 > 1.0 {
        return vec3<f32>(-1.0, 0.0, 0.0);
    }
    return vec3<f32>(dot(e2, qv) * inv_det, b1, b2);
}

// Whether the mask of triangle `tri` lets the ray stop at (b1, b2): the CPU's
// `Scene::mask_accepts`, with the same coin per (mask seed, soup index).
fn mask_accepts(tri: u32, b1: f32, b2: f32, mask_seed: vec2<u32>) -> bool {
    let id = bitcast<u32>(triangles[3u * tri + 1u].w);
    if (id & 0x80000000u) == 0u {
        return true;
    }
    let material = materials[bitcast<u32>(triangles[3u * tri].w)];
    let opacity = clamp(material_opacity(material, triangle_uv(tri, b1, b2)), 0.0, 1.0);
    let coin = hash_to_unit(hash2(mask_seed, vec2<u32>(id & 0x7fffffffu, 0u)));
    return opacity >= 1.0 || coin < opacity;
}

const SPHERE_BIT: u32 = 0x80000000u;
const NO_HIT: u32 = 0xffffffffu;
const SPHERE_MASK_TAG: vec2<u32> = vec2<u32>(0xc0de0001u, 0x5fe7e3a5u);

// `Sphere::intersect`: the first crossing in (t_min, t_max), or -1.
fn sphere_intersect(i: u32, o: vec3<f32>, d: vec3<f32>, t_min: f32, t_max: f32) -> f32 {
    let cr = spheres[2u * i];
    let f = o - cr.xyz;
    let b = -dot(f, d);
    let l = f + d * b;
    let discr = cr.w * cr.w - dot(l, l);
    if discr < 0.0 {
        return -1.0;
    }
    let q = b + select(-1.0, 1.0, b >= 0.0) * sqrt(discr);
    let c = dot(f, f) - cr.w * cr.w;
    var t0 = 0.0;
    var t1 = 0.0;
    if q != 0.0 {
        t0 = c / q;
        t1 = q;
    }
    if t0 > t1 {
        let t = t0;
        t0 = t1;
        t1 = t;
    }
    if t0 > t_min && t0 < t_max {
        return t0;
    }
    if t1 > t_min && t1 < t_max {
        return t1;
    }
    return -1.0;
}

// `Sphere::surface`: unit normal (outward, or inward where flipped) and uv at `p`.
fn sphere_surface(i: u32, p: vec3<f32>) -> Interaction {
    let cr = spheres[2u * i];
    let m = spheres[2u * i + 1u];
    let v = (p - cr.xyz) / cr.w;
    let d = select(vec3<f32>(0.0, 0.0, 1.0), normalize(v), dot(v, v) > 0.0);
    var u = atan2(d.y, d.x) * INV_PI * 0.5;
    u = u - floor(u);
    if u >= 1.0 {
        u = 0.0;
    }
    let uv = vec2<f32>(u, 1.0 - acos(clamp(d.z, -1.0, 1.0)) * INV_PI);
    let n = select(d, -d, (bitcast<u32>(m.y) & 1u) != 0u);
    return Interaction(p, n, n, uv, bitcast<u32>(m.x), vec3<f32>(-d.y, d.x, 0.0) * (2.0 * PI * cr.w));
}

// `Scene::sphere_hit`: the first crossing of sphere `i` before `t_max` that its mask lets
// stop the ray, or -1.
fn sphere_hit(i: u32, o: vec3<f32>, d: vec3<f32>, t_max: f32, mask_seed: vec2<u32>) -> f32 {
    let m = spheres[2u * i + 1u];
    var t_min = 0.0;
    for (var crossing = 0u; crossing < 2u; crossing++) {
        let t = sphere_intersect(i, o, d, t_min, t_max);
        if t < 0.0 {
            return -1.0;
        }
        if (bitcast<u32>(m.y) & 2u) == 0u {
            return t;
        }
        let opacity = clamp(material_opacity(materials[bitcast<u32>(m.x)], sphere_surface(i, o + d * t).uv), 0.0, 1.0);
        let coin = hash_to_unit(hash4(mask_seed, SPHERE_MASK_TAG, vec2<u32>(i, 0u), vec2<u32>(crossing, 0u)));
        if opacity >= 1.0 || coin < opacity {
            return t;
        }
        t_min = t;
    }
    return -1.0;
}

fn octant_inv4(dir: vec3<f32>) -> u32 {
    return select(0x04040404u, 0u, dir.x < 0.0) | select(0x02020202u, 0u, dir.y < 0.0) | select(0x01010101u, 0u, dir.z < 0.0);
}

// The closest hit before `t_max` (any_hit: the first found, for shadow rays): triangles
// through the BVH, then spheres by brute force, as the CPU's `Scene::intersect`.
fn trace(origin: vec3<f32>, dir: vec3<f32>, t_max_in: f32, mask_seed: vec2<u32>, any_hit: bool) -> Hit {
    var hit = trace_triangles(origin, dir, t_max_in, mask_seed, any_hit);
    if any_hit && hit.tri != NO_HIT {
        return hit;
    }
    for (var i = 0u; i < globals.shapes.x; i++) {
        let t = sphere_hit(i, origin, dir, hit.t, mask_seed);
        if t >= 0.0 {
            hit = Hit(t, SPHERE_BIT | i, 0.0, 0.0);
            if any_hit {
                return hit;
            }
        }
    }
    return hit;
}

fn trace_triangles(origin: vec3<f32>, dir: vec3<f32>, t_max_in: f32, mask_seed: vec2<u32>, any_hit: bool) -> Hit {
    var hit = Hit(t_max_in, NO_HIT, 0.0, 0.0);
    if globals.dome.w == 0u {
        return hit;
    }
    let inv_dir = vec3<f32>(safe_inverse(dir.x), safe_inverse(dir.y), safe_inverse(dir.z));
    let oct_inv4 = octant_inv4(dir);
    var stack: array<vec2<u32>, STACK_SIZE>;
    var sp = 0u;
    var node_group = vec2<u32>(0u, 0x80000000u);
    var tri_group = vec2<u32>(0u, 0u);
    loop {
        if (node_group.y & 0xff000000u) != 0u {
            let hits_imask = node_group.y;
            let child_bit = firstLeadingBit(hits_imask);
            node_group.y &= ~(1u << child_bit);
            if (node_group.y & 0xff000000u) != 0u {
                if sp < STACK_SIZE {
                    stack[sp] = node_group;
                    sp += 1u;
                }
            }
            let slot = (child_bit - 24u) ^ (oct_inv4 & 0xffu);
            let relative = countOneBits(hits_imask & ~(0xffffffffu << slot));
            let child = node_group.x + relative;
            let mask = intersect_node(child, origin, dir, inv_dir, hit.t, oct_inv4);
            let n1 = nodes[5u * child + 1u];
            node_group = vec2<u32>(n1.x, (mask & 0xff000000u) | (nodes[5u * child].w >> 24u));
            tri_group = vec2<u32>(n1.y, mask & 0x00ffffffu);
        } else {
            node_group = vec2<u32>(0u, 0u);
        }
        loop {
            if tri_group.y == 0u {
                break;
            }
            let local = firstLeadingBit(tri_group.y);
            tri_group.y &= ~(1u << local);
            let tri = tri_group.x + local;
            let tb = intersect_triangle(tri, origin, dir);
            if tb.x > 0.0 && tb.x < hit.t && mask_accepts(tri, tb.y, tb.z, mask_seed) {
                hit = Hit(tb.x, tri, tb.y, tb.z);
                if any_hit {
                    return hit;
                }
            }
        }
        if (node_group.y & 0xff000000u) == 0u {
            if sp == 0u {
                break;
            }
            sp -= 1u;
            node_group = stack[sp];
        }
    }
    return hit;
}

// A surface point: what shading needs of a hit.
struct Interaction {
    p: vec3<f32>,
    // Geometric normal, on the shading normal's side.
    ng: vec3<f32>,
    ns: vec3<f32>,
    uv: vec2<f32>,
    material: u32,
    // The surface's derivative along u: the shading frame's first tangent.
    dp_du: vec3<f32>,
}

fn interaction(origin: vec3<f32>, dir: vec3<f32>, h: Hit) -> Interaction {
    if (h.tri & SPHERE_BIT) != 0u {
        return sphere_surface(h.tri & ~SPHERE_BIT, origin + dir * h.t);
    }
    let t0 = triangles[3u * h.tri];
    let t1 = triangles[3u * h.tri + 1u];
    let t2 = triangles[3u * h.tri + 2u];
    let b0 = 1.0 - h.b1 - h.b2;
    let p = t0.xyz * b0 + t1.xyz * h.b1 + t2.xyz * h.b2;
    let c = cross(t1.xyz - t0.xyz, t2.xyz - t0.xyz);
    let face_normal = select(vec3<f32>(0.0), normalize(c), dot(c, c) > 0.0);
    var ng = face_normal;
    var ns = ng;
    let flags = bitcast<u32>(t2.w);
    if (flags & 1u) != 0u {
        let n = attributes[5u * h.tri].xyz * b0 + attributes[5u * h.tri + 1u].xyz * h.b1 + attributes[5u * h.tri + 2u].xyz * h.b2;
        if dot(n, n) > 0.0 {
            ns = normalize(n);
            // With vertex normals, they define the front side (pbrt-v4, section 6.5.3).
            if dot(ns, ng) < 0.0 {
                ng = -ng;
            }
        }
    }
    return Interaction(p, ng, ns, triangle_uv(h.tri, h.b1, h.b2), bitcast<u32>(t0.w), triangle_dp_du(h.tri, face_normal));
}

// `TriangleSoup::partials_with_normal`'s dp/du: from the vertex uvs (pbrt-v4, eq. 6.7), else
// the first tangent of the face normal's frame.
fn triangle_dp_du(tri: u32, face_normal: vec3<f32>) -> vec3<f32> {
    let p0 = triangles[3u * tri].xyz;
    let dp0 = triangles[3u * tri + 1u].xyz - p0;
    let dp1 = triangles[3u * tri + 2u].xyz - p0;
    if (bitcast<u32>(triangles[3u * tri + 2u].w) & 2u) != 0u {
        let a = attributes[5u * tri + 3u];
        let b = attributes[5u * tri + 4u];
        let duv0 = a.zw - a.xy;
        let duv1 = b.xy - a.xy;
        let det = duv0.x * duv1.y - duv0.y * duv1.x;
        if det != 0.0 {
            let inv = 1.0 / det;
            let dp_du = (dp0 * duv1.y - dp1 * duv0.y) * inv;
            let dp_dv = (dp1 * duv0.x - dp0 * duv1.x) * inv;
            if all(abs(dp_du) < vec3<f32>(3.4e38)) && all(abs(dp_dv) < vec3<f32>(3.4e38)) {
                return dp_du;
            }
        }
    }
    let n = select(vec3<f32>(0.0, 0.0, 1.0), face_normal, dot(face_normal, face_normal) > 0.0);
    return frame_from_normal(n)[0];
}

// The shading frame of skyport's `frame_from_tangent`: normal `n`, first tangent `tangent`
// made orthogonal to it (Gram-Schmidt), the normal's own frame where that is degenerate.
fn frame_from_tangent(n: vec3<f32>, tangent: vec3<f32>) -> mat3x3<f32> {
    let s = tangent - n * dot(n, tangent);
    let len2 = dot(s, s);
    if len2 > 1e-10 * dot(tangent, tangent) && len2 > 0.0 && len2 < 3.4e38 {
        let u = s * (1.0 / sqrt(len2));
        return mat3x3<f32>(u, cross(n, u), n);
    }
    return frame_from_normal(n);
}

// The shading frame at a hit (skyport's `SurfaceInteraction::shading_frame`).
fn shading_frame(si: Interaction) -> mat3x3<f32> {
    return frame_from_tangent(si.ns, si.dp_du);
}

// The CPU's `offset_ray_origin` (pbrt-v4's integer-ulp offset along the normal, Waechter
// and Binder 2019, "A Fast and Robust Method for Avoiding Self-Intersection").
fn offset_ray_origin(p: vec3<f32>, ng: vec3<f32>, dir: vec3<f32>) -> vec3<f32> {
    let n = select(ng, -ng, dot(ng, dir) < 0.0);
    var out = p;
    for (var k = 0u; k < 3u; k++) {
        let of_i = i32(256.0 * n[k]);
        let offset = select(of_i, -of_i, p[k] < 0.0);
        let p_i = bitcast<f32>(bitcast<i32>(p[k]) + offset);
        out[k] = select(p_i, p[k] + (1.0 / 65536.0) * n[k], abs(p[k]) < 1.0 / 32.0);
    }
    return out;
}
