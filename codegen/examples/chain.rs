//! Writes the RON model of an N-joint spatial chain for the scaling benchmark
//! (bench/scaling/run.sh): `cargo run --release -p arm-codegen --example chain -- N`.
//!
//! Joint k turns about z, y or x in turn (k mod 3), its origin 0.2 m along the previous
//! link with a 0.3 rad roll-pitch-yaw twist, so no two consecutive axes are parallel and
//! none of the expanded form's angle-sum shortcuts apply; every link has a mass of 1 kg at
//! its middle and a full (non-diagonal) inertia tensor.
fn main() {
    let n: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .expect("usage: chain N");
    let mut out = format!(
        "(\n    name: \"chain{n}\",\n    description: \"{n}-joint spatial chain for the scaling benchmark\",\n    gravity: (0.0, 0.0, -9.81),\n    links: [\n        (name: \"base\"),\n"
    );
    for k in 1..=n {
        out += &format!(
            "        (name: \"link{k}\", mass: 1.0, com: (0.1, 0.01, 0.02), inertia: (ixx: 0.004, iyy: 0.005, izz: 0.006, ixy: 0.0001, ixz: -0.0002, iyz: 0.0003)),\n"
        );
    }
    out += "    ],\n    joints: [\n";
    for k in 1..=n {
        let parent = if k == 1 {
            "base".to_string()
        } else {
            format!("link{}", k - 1)
        };
        let axis = ["(0.0, 0.0, 1.0)", "(0.0, 1.0, 0.0)", "(1.0, 0.0, 0.0)"][(k - 1) % 3];
        let x = if k == 1 { 0.0 } else { 0.2 };
        out += &format!(
            "        (name: \"j{k}\", parent: \"{parent}\", child: \"link{k}\", origin: (xyz: ({x}, 0.0, 0.05), rpy: (0.3, 0.0, 0.0)), axis: {axis}),\n"
        );
    }
    out += &format!("    ],\n    end_effector: (link: \"link{n}\", point: (0.2, 0.0, 0.0)),\n)\n");
    print!("{out}");
}
