// Trigonometry for `real = f32`: the hardware builtins.
fn r_sin(x: real) -> real { return sin(x); }
fn r_cos(x: real) -> real { return cos(x); }
fn r_atan(x: real) -> real { return atan(x); }
