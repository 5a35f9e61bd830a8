// The figure pass: every primitive of a laid-out figure (figure::layout::Scene)
// as a screen-space quad whose fragment computes its own analytic coverage:
// axis-aligned boxes by area, lines and discs by distance, triangles by edge
// distance, glyphs from the coverage atlas, heat maps from their image (each
// resampled to device pixels and coloured on the CPU:
// src/render/figure_pass/heat.rs), colorbars through `colormap()`
// (shaders/shared/colormap.wgsl, joined in front of this file). Pixel
// coordinates: origin top left, y down.

struct Globals {
    size_px: vec2<f32>,
    _pad: vec2<f32>,
};

@group(0) @binding(0) var<uniform> globals: Globals;
@group(0) @binding(1) var atlas: texture_2d<f32>;
@group(0) @binding(2) var colormap_lut: texture_2d<f32>;
// A heat map's RGBA8 image, one texel per device pixel from its top-left
// pixel (a.xy of the heat-map quad).
@group(1) @binding(0) var heat_tex: texture_2d<f32>;

// Primitive kinds (mirror `Kind` in `src/render/figure_pass/draw.rs`).
const KIND_RECT: u32 = 0u;
const KIND_SEGMENT: u32 = 1u;
const KIND_DISC: u32 = 2u;
const KIND_TRIANGLE: u32 = 3u;
const KIND_GLYPH: u32 = 4u;
const KIND_HEATMAP: u32 = 5u;
const KIND_COLORBAR: u32 = 6u;

// Per-primitive parameters `a`, `b` by kind (built by `Params` in
// `src/render/figure_pass/draw.rs`; `_` unused):
//   KIND_RECT      a = (x0, y0, x1, y1)
//   KIND_SEGMENT   a = (p.x, p.y, q.x, q.y), b = (half width, butt cap 0/1, _, _)
//   KIND_DISC      a = (centre x, centre y, radius, _)
//   KIND_TRIANGLE  a = (p0.x, p0.y, p1.x, p1.y), b = (p2.x, p2.y, _, _)
//   KIND_GLYPH     none (uv is the atlas texel)
//   KIND_HEATMAP   a = (left column, top row, _, _) of its image, device px
//   KIND_COLORBAR  a = (_, _, LUT row, _) (uv.y is t)
struct VertexIn {
    @location(0) pos: vec2<f32>,
    @location(1) uv: vec2<f32>,
    @location(2) kind: u32,
    @location(3) color: vec4<f32>,
    @location(4) a: vec4<f32>,
    @location(5) b: vec4<f32>,
};

struct VertexOut {
    @builtin(position) clip: vec4<f32>,
    @location(0) uv: vec2<f32>,
    @location(1) @interpolate(flat) kind: u32,
    @location(2) @interpolate(flat) color: vec4<f32>,
    @location(3) @interpolate(flat) a: vec4<f32>,
    @location(4) @interpolate(flat) b: vec4<f32>,
};

@vertex
fn vs_main(v: VertexIn) -> VertexOut {
    var o: VertexOut;
    let ndc = vec2<f32>(v.pos.x / globals.size_px.x * 2.0 - 1.0, 1.0 - v.pos.y / globals.size_px.y * 2.0);
    o.clip = vec4<f32>(ndc, 0.0, 1.0);
    o.uv = v.uv;
    o.kind = v.kind;
    o.color = v.color;
    o.a = v.a;
    o.b = v.b;
    return o;
}

fn box_coverage(p: vec2<f32>, r: vec4<f32>) -> f32 {
    let cx = clamp(min(p.x + 0.5, r.z) - max(p.x - 0.5, r.x), 0.0, 1.0);
    let cy = clamp(min(p.y + 0.5, r.w) - max(p.y - 0.5, r.y), 0.0, 1.0);
    return cx * cy;
}

fn segment_coverage(p: vec2<f32>, a: vec2<f32>, b: vec2<f32>, hw: f32, butt: bool) -> f32 {
    let d = b - a;
    let len = length(d);
    let max_cov = min(1.0, 2.0 * hw);
    if (len < 1e-6) {
        return select(clamp(hw + 0.5 - length(p - a), 0.0, max_cov), 0.0, butt);
    }
    let t = d / len;
    let along = dot(p - a, t);
    let across = abs(dot(p - a, vec2<f32>(-t.y, t.x)));
    if (butt) {
        let c_across = clamp(hw + 0.5 - across, 0.0, max_cov);
        let c_along = clamp(min(along, len - along) + 0.5, 0.0, 1.0);
        return c_across * c_along;
    }
    let s = clamp(along, 0.0, len);
    let dist = length(p - (a + t * s));
    return clamp(hw + 0.5 - dist, 0.0, max_cov);
}

fn edge_distance(p: vec2<f32>, a: vec2<f32>, b: vec2<f32>, orient: f32) -> f32 {
    let e = b - a;
    let l = max(length(e), 1e-6);
    return orient * (e.x * (p.y - a.y) - e.y * (p.x - a.x)) / l;
}

fn triangle_coverage(p: vec2<f32>, p0: vec2<f32>, p1: vec2<f32>, p2: vec2<f32>) -> f32 {
    let area = (p1.x - p0.x) * (p2.y - p0.y) - (p1.y - p0.y) * (p2.x - p0.x);
    let orient = select(-1.0, 1.0, area >= 0.0);
    let d = min(min(edge_distance(p, p0, p1, orient), edge_distance(p, p1, p2, orient)),
                edge_distance(p, p2, p0, orient));
    return clamp(d + 0.5, 0.0, 1.0);
}

// Every branch stays cheap: a software rasteriser runs each branch of this
// switch for every fragment, whatever its kind.
@fragment
fn fs_main(in: VertexOut) -> @location(0) vec4<f32> {
    let p = in.clip.xy;
    var cov = 1.0;
    var rgb = in.color.rgb;
    switch in.kind {
        case KIND_RECT: {
            cov = box_coverage(p, in.a);
        }
        case KIND_SEGMENT: {
            cov = segment_coverage(p, in.a.xy, in.a.zw, in.b.x, in.b.y > 0.5);
        }
        case KIND_DISC: {
            cov = clamp(in.a.z + 0.5 - length(p - in.a.xy), 0.0, 1.0);
        }
        case KIND_TRIANGLE: {
            cov = triangle_coverage(p, in.a.xy, in.a.zw, in.b.xy);
        }
        case KIND_GLYPH: {
            cov = textureLoad(atlas, vec2<i32>(floor(in.uv)), 0).r;
        }
        case KIND_HEATMAP: {
            // The quad covers exactly the image's pixels.
            let last = vec2<i32>(textureDimensions(heat_tex)) - vec2<i32>(1);
            let texel = clamp(vec2<i32>(floor(p)) - vec2<i32>(in.a.xy), vec2<i32>(0), last);
            rgb = textureLoad(heat_tex, texel, 0).rgb;
        }
        case KIND_COLORBAR: {
            rgb = colormap(i32(in.a.z), in.uv.y).rgb;
        }
        default: {
            cov = 0.0;
        }
    }
    return vec4<f32>(rgb, in.color.a * cov);
}
