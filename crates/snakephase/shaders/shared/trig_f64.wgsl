// Trigonometry for `real = f64`. Vulkan's GLSL.std.450 sin/cos/atan accept
// only 16- and 32-bit floats, so f64 shaders evaluate them here: Cody–Waite
// reduction by π/2 and Taylor polynomials on |r| ≤ π/4 (truncation below
// 1e-18), and two argument halvings for atan. Tested against the CPU twin to
// 1e-9 relative through the whole field pass.

const PIO2_HI: f64 = 1.5707963267341256;      // π/2 upper bits
const PIO2_MID: f64 = 6.077100506506192e-11;  // next bits
const PIO2_LO: f64 = 2.0222662487959506e-21;  // remainder
const TWO_OVER_PI: f64 = 0.6366197723675814;

// sin and cos of |r| ≤ π/4.
fn poly_sin(r: f64) -> f64 {
    let r2 = r * r;
    var t: f64 = 1.0 / 355687428096000.0;              // 1/17!
    t = t * r2 * -1.0 + 1.0 / 1307674368000.0;        // 1/15!
    t = t * r2 * -1.0 + 1.0 / 6227020800.0;           // 1/13!
    t = t * r2 * -1.0 + 1.0 / 39916800.0;             // 1/11!
    t = t * r2 * -1.0 + 1.0 / 362880.0;               // 1/9!
    t = t * r2 * -1.0 + 1.0 / 5040.0;                 // 1/7!
    t = t * r2 * -1.0 + 1.0 / 120.0;                  // 1/5!
    t = t * r2 * -1.0 + 1.0 / 6.0;                    // 1/3!
    t = t * r2 * -1.0 + 1.0;
    return r * t;
}

fn poly_cos(r: f64) -> f64 {
    let r2 = r * r;
    var t: f64 = 1.0 / 20922789888000.0;               // 1/16!
    t = t * r2 * -1.0 + 1.0 / 87178291200.0;          // 1/14!
    t = t * r2 * -1.0 + 1.0 / 479001600.0;            // 1/12!
    t = t * r2 * -1.0 + 1.0 / 3628800.0;              // 1/10!
    t = t * r2 * -1.0 + 1.0 / 40320.0;                // 1/8!
    t = t * r2 * -1.0 + 1.0 / 720.0;                  // 1/6!
    t = t * r2 * -1.0 + 1.0 / 24.0;                   // 1/4!
    t = t * r2 * -1.0 + 1.0 / 2.0;                    // 1/2!
    t = t * r2 * -1.0 + 1.0;
    return t;
}

// (sin x, cos x) for |x| up to a few hundred radians.
fn sincos64(x: f64) -> vec2<f64> {
    let kf = floor(x * TWO_OVER_PI + 0.5);
    let r = ((x - kf * PIO2_HI) - kf * PIO2_MID) - kf * PIO2_LO;
    let s = poly_sin(r);
    let c = poly_cos(r);
    // quadrant k mod 4, valid for negative k too
    let q = i32(kf - 4.0 * floor(kf * 0.25));
    if (q == 0) { return vec2<f64>(s, c); }
    if (q == 1) { return vec2<f64>(c, -s); }
    if (q == 2) { return vec2<f64>(-s, -c); }
    return vec2<f64>(-c, s);
}

fn r_sin(x: real) -> real { return sincos64(x).x; }
fn r_cos(x: real) -> real { return sincos64(x).y; }

fn r_atan(x: real) -> real {
    let ax = abs(x);
    let big = ax > 1.0;
    var t: f64 = select(ax, 1.0 / ax, big);
    // atan(t) = 2 atan(t / (1 + sqrt(1 + t²))), twice: t ≤ tan(π/16).
    t = t / (1.0 + sqrt(1.0 + t * t));
    t = t / (1.0 + sqrt(1.0 + t * t));
    let t2 = t * t;
    var p: f64 = 0.0;
    for (var n = 31; n >= 1; n = n - 2) {
        let sign = select(f64(1.0), f64(-1.0), ((n - 1) / 2) % 2 == 1);
        p = p * t2 + sign / f64(n);
    }
    var a = 4.0 * t * p;
    a = select(a, (PIO2_HI - a) + PIO2_MID, big);
    return select(a, -a, x < 0.0);
}
