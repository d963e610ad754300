// The argument must be one string literal.
arm_macros::arm_model!(models / arm);

fn main() {}
