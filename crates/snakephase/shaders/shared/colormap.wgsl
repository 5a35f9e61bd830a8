// Colormap lookup, shared by every pass that colours values.
// The including shader declares `colormap_lut`: a texture_2d<f32> of
// Rgba8Unorm, 256 entries wide, one colormap per row. CPU twin:
// `figure::Colormap::eval` (linear interpolation between entries).

const COLORMAP_SIZE: f32 = 256.0;

fn colormap(row: i32, t: f32) -> vec4<f32> {
    let x = clamp(t, 0.0, 1.0) * (COLORMAP_SIZE - 1.0);
    let i = min(i32(floor(x)), i32(COLORMAP_SIZE) - 2);
    let f = x - f32(i);
    let a = textureLoad(colormap_lut, vec2<i32>(i, row), 0);
    let b = textureLoad(colormap_lut, vec2<i32>(i + 1, row), 0);
    return vec4<f32>(mix(a.rgb, b.rgb, f), 1.0);
}
