//! URDF import: the two robots in `models/`, small hand-written files whose merged masses,
//! centres of mass and inertias are derived by hand in the comments, the RON round trip, and
//! every refused file of `models/invalid/urdf/` with its located message (snapshotted).
//! Nothing here derives dynamics: the imports are checked as models, which keeps this fast.

use std::f64::consts::FRAC_PI_2;
use std::path::{Path, PathBuf};

use arm_codegen::model::{urdf, JointKind, Model, ModelError};
use arm_tests::workspace_root;

fn load(relative: &str) -> Model {
    Model::load(workspace_root().join(relative)).unwrap_or_else(|e| panic!("{e}"))
}

fn parse(text: &str) -> Model {
    Model::parse(text, "test.urdf").unwrap_or_else(|e| panic!("{e}\n{text}"))
}

fn link<'m>(m: &'m Model, name: &str) -> &'m arm_codegen::model::LinkSpec {
    m.links
        .iter()
        .find(|l| l.name == name)
        .unwrap_or_else(|| panic!("no link `{name}` in {:?}", names(m)))
}

fn names(m: &Model) -> Vec<&str> {
    m.links.iter().map(|l| l.name.as_str()).collect()
}

fn joint_names(m: &Model) -> Vec<&str> {
    m.joints.iter().map(|j| j.name.as_str()).collect()
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn the_ur5_imports_as_six_revolute_joints_with_its_limits() {
    let m = load("models/ur5.urdf");
    assert_eq!(m.name, "ur5");
    assert_eq!(m.dof(), 6);
    assert_eq!(
        joint_names(&m),
        [
            "shoulder_pan_joint",
            "shoulder_lift_joint",
            "elbow_joint",
            "wrist_1_joint",
            "wrist_2_joint",
            "wrist_3_joint"
        ]
    );
    assert!(m.joints.iter().all(|j| j.kind == JointKind::Revolute));
    // The file's <limit> elements.
    let limits: Vec<(f64, f64, f64, f64)> = m
        .joints
        .iter()
        .map(|j| (j.limits.0, j.limits.1, j.limits.2, j.velocity_limit))
        .collect();
    // The file's limits are 2π and π to 12 digits, as written there.
    #[allow(clippy::approx_constant)]
    let (turn, half) = (6.28318530718, 3.14159265359);
    assert_eq!(
        limits,
        [
            (-turn, turn, 150.0, 3.15),
            (-turn, turn, 150.0, 3.15),
            (-half, half, 150.0, 3.15),
            (-turn, turn, 28.0, 3.2),
            (-turn, turn, 28.0, 3.2),
            (-turn, turn, 28.0, 3.2),
        ]
    );
    // world ← base_link ← base are fixed together: one root; ee_link and tool0 merge into
    // wrist_3_link.
    assert_eq!(
        names(&m),
        [
            "world",
            "shoulder_link",
            "upper_arm_link",
            "forearm_link",
            "wrist_1_link",
            "wrist_2_link",
            "wrist_3_link"
        ]
    );
    assert_eq!(m.links[m.root_link].name, "world");
    assert_eq!(link(&m, "world").mass, 4.0, "base_link's mass");
    // The sum of the file's masses (ee_link, tool0, base and world are massless).
    let total: f64 = m.links.iter().map(|l| l.mass).sum();
    assert!(close(
        total,
        4.0 + 3.7 + 8.393 + 2.275 + 1.219 + 1.219 + 0.1879,
        1e-12
    ));
    // Default end effector: ee_link (tied with tool0, both 0.0823 m along y of wrist_3_link;
    // ee_link comes first in the file).
    let (ee_link, point) = m.end_effector;
    assert_eq!(m.links[ee_link].name, "wrist_3_link");
    assert_eq!(point, [0.0, 0.0823, 0.0]);
}

#[test]
fn the_panda_imports_as_seven_joints_with_the_hand_merged_into_link_7() {
    let m = load("models/panda.urdf");
    assert_eq!(m.dof(), 7);
    assert_eq!(
        joint_names(&m),
        (1..=7)
            .map(|k| format!("panda_joint{k}"))
            .collect::<Vec<_>>()
    );
    assert_eq!(m.joints[3].limits, (-3.0718, -0.0698, 87.0));
    assert_eq!(m.joints[5].limits, (-0.0175, 3.7525, 12.0));
    assert_eq!(m.joints[6].velocity_limit, 2.61);
    assert_eq!(m.links.len(), 8, "{:?}", names(&m));
    // Link 7 carries link 8 (massless, 0.107 m up z), the hand (0.73 kg, turned −π/4 about z,
    // COM (−0.01, 0, 0.03) in its frame) and two fingers (0.015 kg each, 0.0584 m above the
    // hand). Rz(−π/4)·(−0.01, 0, 0) = (−0.01·cos45°, +0.01·sin45°, 0).
    let s = 0.5_f64.sqrt();
    let bodies = [
        (0.735522, [0.010517, -0.004252, 0.061597]),
        (0.73, [-0.01 * s, 0.01 * s, 0.107 + 0.03]),
        (0.015, [0.0, 0.0, 0.107 + 0.0584]),
        (0.015, [0.0, 0.0, 0.107 + 0.0584]),
    ];
    let mass: f64 = bodies.iter().map(|b| b.0).sum();
    let l7 = link(&m, "panda_link7");
    assert!(close(l7.mass, 1.495522, 1e-15), "{}", l7.mass);
    for i in 0..3 {
        let com = bodies.iter().map(|b| b.0 * b.1[i]).sum::<f64>() / mass;
        assert!(close(l7.com[i], com, 1e-15), "{i}: {} vs {com}", l7.com[i]);
    }
    // The tool centre point: 0.107 + 0.1034 above link 7's origin (the −π/4 turn is about z).
    let (ee_link, point) = m.end_effector;
    assert_eq!(m.links[ee_link].name, "panda_link7");
    assert!(point[0] == 0.0 && point[1] == 0.0 && close(point[2], 0.2104, 1e-15));
}

/// A revolute arm carrying a bracket on a fixed joint, and a continuous wrist below the
/// bracket: the bracket merges into the arm, the wrist is re-expressed in the arm's frame.
const MERGE: &str = r#"<?xml version="1.0"?>
<robot name="merge">
  <link name="base"/>
  <link name="arm">
    <inertial>
      <mass value="2"/>
      <inertia ixx="0.1" ixy="0" ixz="0" iyy="0.2" iyz="0" izz="0.3"/>
    </inertial>
  </link>
  <link name="bracket">
    <inertial>
      <origin xyz="0 0.5 0.3"/>
      <mass value="1"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.03"/>
    </inertial>
  </link>
  <link name="tip">
    <inertial>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <joint name="pivot" type="revolute">
    <parent link="base"/>
    <child link="arm"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1" upper="1" effort="20" velocity="1.5"/>
  </joint>
  <joint name="mount" type="fixed">
    <parent link="arm"/>
    <child link="bracket"/>
    <origin xyz="1 0 0" rpy="0 0 1.5707963267948966"/>
  </joint>
  <joint name="wrist" type="continuous">
    <parent link="bracket"/>
    <child link="tip"/>
    <origin xyz="0 0.2 0"/>
    <axis xyz="1 0 0"/>
    <limit effort="3" velocity="4"/>
  </joint>
</robot>
"#;

#[test]
fn a_fixed_joint_merges_mass_centre_of_mass_and_inertia() {
    let m = parse(MERGE);
    assert_eq!(names(&m), ["base", "arm", "tip"]);
    let arm = link(&m, "arm");
    // The bracket in the arm's frame: Rz(π/2) maps (x, y, z) to (−y, x, z), so its COM
    // (0, 0.5, 0.3) sits at (1, 0, 0) + (−0.5, 0, 0.3) = (0.5, 0, 0.3), and its moments
    // (0.01, 0.02, 0.03) about its x, y, z become (0.02, 0.01, 0.03) about the arm's.
    // Mass 2 + 1 = 3; COM (2·0 + 1·0.5, 0, 2·0 + 1·0.3) / 3 = (1/6, 0, 0.1).
    assert_eq!(arm.mass, 3.0);
    assert!(
        close(arm.com[0], 1.0 / 6.0, 1e-16) && arm.com[1] == 0.0 && close(arm.com[2], 0.1, 1e-16)
    );
    // Inertia about the arm's origin O: the arm's own diag(0.1, 0.2, 0.3) (its COM is at O)
    // plus the bracket's diag(0.02, 0.01, 0.03) + 1·(|c|²E − c cᵀ) with c = (0.5, 0, 0.3),
    // |c|² = 0.34: xx 0.02 + 0.09 = 0.11, yy 0.01 + 0.34 = 0.35, zz 0.03 + 0.25 = 0.28,
    // xz −0.15. So I_O = [[0.21, 0, −0.15], [0, 0.55, 0], [−0.15, 0, 0.58]].
    // Moved to the COM g = (1/6, 0, 0.1): I_G = I_O − 3·(|g|²E − g gᵀ), |g|² = 1/36 + 0.01:
    // xx 0.21 − 3·0.01 = 0.18; yy 0.55 − 3·(1/36 + 0.01) = 0.52 − 1/12; zz 0.58 − 3/36 =
    // 0.58 − 1/12; xz −0.15 + 3·(1/6)·0.1 = −0.1.
    let want = [
        [0.18, 0.0, -0.1],
        [0.0, 0.52 - 1.0 / 12.0, 0.0],
        [-0.1, 0.0, 0.58 - 1.0 / 12.0],
    ];
    for i in 0..3 {
        for j in 0..3 {
            assert!(
                close(arm.inertia[i][j], want[i][j], 1e-15),
                "I[{i}][{j}] = {} vs {}",
                arm.inertia[i][j],
                want[i][j]
            );
        }
    }
    // The wrist below the bracket, re-expressed in the arm's frame: origin (1, 0, 0) +
    // Rz(π/2)·(0, 0.2, 0) = (0.8, 0, 0), turned by yaw π/2 like the bracket.
    let wrist = &m.joints[1];
    assert_eq!(m.links[wrist.parent].name, "arm");
    assert!(close(wrist.xyz[0], 0.8, 1e-16) && wrist.xyz[1] == 0.0 && wrist.xyz[2] == 0.0);
    assert_eq!(wrist.rpy, [0.0, 0.0, FRAC_PI_2]);
    assert_eq!(wrist.axis, [1.0, 0.0, 0.0]);
    // Continuous: no position limits, the effort and speed kept.
    assert_eq!(wrist.limits, (f64::NEG_INFINITY, f64::INFINITY, 3.0));
    assert_eq!(wrist.velocity_limit, 4.0);
    // The deepest link is the tip.
    assert_eq!(m.links[m.end_effector.0].name, "tip");
    assert_eq!(m.end_effector.1, [0.0; 3]);
    // What was merged is said.
    let notes = urdf::import(MERGE, "merge.urdf", &urdf::ImportOptions::default())
        .unwrap()
        .notes
        .join("\n");
    assert!(notes.contains("`mount` (`bracket` into `arm`)"), "{notes}");
}

/// A rod, a slider and a spinner: inertial rotation, damping, prismatic, unlimited continuous.
const FEATURES: &str = r#"<robot name="features">
  <link name="base"/>
  <link name="rod">
    <inertial>
      <origin xyz="0.25 0 0" rpy="0 1.5707963267948966 0"/>
      <mass value="1.5"/>
      <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.03" iyz="0" izz="0.03"/>
    </inertial>
  </link>
  <link name="slider">
    <inertial>
      <mass value="0.4"/>
      <inertia ixx="0.0001" ixy="0" ixz="0" iyy="0.0001" iyz="0" izz="0.0001"/>
    </inertial>
  </link>
  <link name="spinner">
    <inertial>
      <mass value="0.1"/>
      <inertia ixx="0.00001" ixy="0" ixz="0" iyy="0.00001" iyz="0" izz="0.00001"/>
    </inertial>
  </link>
  <joint name="hinge" type="revolute">
    <parent link="base"/>
    <child link="rod"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="8" velocity="3"/>
    <dynamics damping="0.7" friction="0.2"/>
  </joint>
  <joint name="slide" type="prismatic">
    <parent link="rod"/>
    <child link="slider"/>
    <origin xyz="0.5 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="0" upper="0.3" effort="100" velocity="0.5"/>
  </joint>
  <joint name="spin" type="continuous">
    <parent link="slider"/>
    <child link="spinner"/>
    <axis xyz="1 0 0"/>
  </joint>
</robot>
"#;

#[test]
fn an_inertial_rotation_turns_the_tensor_into_link_axes() {
    // The rod's tensor is given along its own x (small I_xx); the inertial frame is pitched by
    // π/2, which takes that x onto the link's −z: the link sees I_zz small, I_xx large.
    let m = parse(FEATURES);
    let rod = link(&m, "rod");
    assert_eq!(
        rod.inertia,
        [[0.03, 0.0, 0.0], [0.0, 0.03, 0.0], [0.0, 0.0, 0.0002]]
    );
    assert_eq!(rod.com, [0.25, 0.0, 0.0], "the origin's xyz is the COM");
}

#[test]
fn damping_prismatic_and_continuous_joints_import() {
    let m = parse(FEATURES);
    let [hinge, slide, spin] = [&m.joints[0], &m.joints[1], &m.joints[2]];
    assert_eq!(hinge.friction, 0.7, "damping is the viscous friction");
    assert_eq!(hinge.coulomb, 0.2, "friction is the Coulomb friction");
    assert_eq!(hinge.limits, (-2.0, 2.0, 8.0));
    assert_eq!(slide.kind, JointKind::Prismatic);
    assert_eq!(slide.limits, (0.0, 0.3, 100.0));
    assert_eq!(slide.velocity_limit, 0.5);
    assert_eq!(spin.kind, JointKind::Revolute);
    assert_eq!(
        spin.limits,
        (f64::NEG_INFINITY, f64::INFINITY, f64::INFINITY),
        "continuous without <limit>: no limits at all"
    );
    assert_eq!(spin.velocity_limit, f64::INFINITY);
    let notes = urdf::import(FEATURES, "features.urdf", &urdf::ImportOptions::default())
        .unwrap()
        .notes
        .join("\n");
    assert!(
        !notes.contains("Coulomb"),
        "the Coulomb friction is kept, not dropped: {notes}"
    );
}

/// Rz(yaw)·Ry(pitch)·Rx(roll), written out here independently of the importer.
fn rpy(r: [f64; 3]) -> [[f64; 3]; 3] {
    let (sr, cr) = r[0].sin_cos();
    let (sp, cp) = r[1].sin_cos();
    let (sy, cy) = r[2].sin_cos();
    let rx = [[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]];
    let ry = [[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]];
    let rz = [[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]];
    mul(&rz, &mul(&ry, &rx))
}

fn mul(a: &[[f64; 3]; 3], b: &[[f64; 3]; 3]) -> [[f64; 3]; 3] {
    let mut out = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            out[i][j] = (0..3).map(|k| a[i][k] * b[k][j]).sum();
        }
    }
    out
}

#[test]
fn a_joint_below_a_pitched_fixed_joint_keeps_its_frame_through_gimbal_lock() {
    // The fixed joint pitches by π/2 and the joint below rolls by 0.3 and yaws by 0.2: their
    // product has pitch π/2, where roll and yaw are not separately determined. Whatever angles
    // the import writes, they must give the same frame.
    let text = r#"<robot name="gimbal">
      <link name="base"/>
      <link name="a"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
      <link name="mount"/>
      <link name="b"><inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
      <joint name="j1" type="continuous"><parent link="base"/><child link="a"/><axis xyz="0 0 1"/></joint>
      <joint name="f" type="fixed"><parent link="a"/><child link="mount"/><origin xyz="0.1 0.2 0.3" rpy="0 1.5707963267948966 0"/></joint>
      <joint name="j2" type="continuous"><parent link="mount"/><child link="b"/><origin xyz="0.4 0 0" rpy="0.3 0 0.2"/><axis xyz="0 1 0"/></joint>
    </robot>"#;
    let m = parse(text);
    let j2 = &m.joints[1];
    assert_eq!(m.links[j2.parent].name, "a");
    let want = mul(&rpy([0.0, FRAC_PI_2, 0.0]), &rpy([0.3, 0.0, 0.2]));
    let got = rpy(j2.rpy);
    for i in 0..3 {
        for j in 0..3 {
            assert!(close(got[i][j], want[i][j], 1e-15), "{got:?} vs {want:?}");
        }
    }
    // Ry(π/2)·(0.4, 0, 0) = (0, 0, −0.4), after the mount's (0.1, 0.2, 0.3).
    assert!(close(j2.xyz[0], 0.1, 1e-16) && close(j2.xyz[1], 0.2, 1e-16));
    assert!(close(j2.xyz[2], 0.3 - 0.4, 1e-16), "{:?}", j2.xyz);
}

#[test]
fn a_branched_tree_imports_every_joint() {
    // Two fingers on one palm: the model's joints form a tree, so both are kept.
    let text = r#"<robot name="gripper">
      <link name="palm"/>
      <link name="left"><inertial><mass value="0.1"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial></link>
      <link name="right"><inertial><mass value="0.1"/><inertia ixx="1e-5" ixy="0" ixz="0" iyy="1e-5" iyz="0" izz="1e-5"/></inertial></link>
      <joint name="left_joint" type="revolute"><parent link="palm"/><child link="left"/><origin xyz="0 0.02 0"/><axis xyz="1 0 0"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint>
      <joint name="right_joint" type="revolute"><parent link="palm"/><child link="right"/><origin xyz="0 -0.02 0"/><axis xyz="-1 0 0"/><limit lower="0" upper="1" effort="1" velocity="1"/></joint>
    </robot>"#;
    let m = parse(text);
    assert_eq!(joint_names(&m), ["left_joint", "right_joint"]);
    assert!(m.joints.iter().all(|j| m.links[j.parent].name == "palm"));
    // Equally deep, equally massive: the first in the file.
    assert_eq!(m.links[m.end_effector.0].name, "left");
}

#[test]
fn the_tool_can_be_named_even_when_it_was_merged() {
    let path = workspace_root().join("models/ur5.urdf");
    let text = std::fs::read_to_string(&path).unwrap();
    let model = |tool| {
        urdf::import(
            &text,
            "models/ur5.urdf",
            &urdf::ImportOptions::with_tool(Some(tool)),
        )
        .and_then(urdf::UrdfImport::into_model)
        .unwrap()
    };
    let m = model("tool0");
    assert_eq!(m.links[m.end_effector.0].name, "wrist_3_link");
    assert_eq!(m.end_effector.1, [0.0, 0.0823, 0.0]);
    let m = model("forearm_link");
    assert_eq!(
        (m.links[m.end_effector.0].name.as_str(), m.end_effector.1),
        ("forearm_link", [0.0; 3])
    );
    let e = urdf::import(
        &text,
        "models/ur5.urdf",
        &urdf::ImportOptions::with_tool(Some("gripper")),
    )
    .unwrap_err();
    let message = e.to_string();
    assert!(
        message.starts_with("error: models/ur5.urdf: tool: the tool link `gripper` is not a link of the robot (links are: base_link, "),
        "{message}"
    );
}

/// Every field of two models, compared exactly.
fn assert_same_model(a: &Model, b: &Model) {
    assert_eq!(a.name, b.name);
    assert_eq!(a.gravity, b.gravity);
    assert_eq!(a.links.len(), b.links.len());
    for (x, y) in a.links.iter().zip(&b.links) {
        assert_eq!(
            (&x.name, x.mass, x.com, x.inertia, x.parent_joint),
            (&y.name, y.mass, y.com, y.inertia, y.parent_joint)
        );
    }
    assert_eq!(a.joints.len(), b.joints.len());
    for (x, y) in a.joints.iter().zip(&b.joints) {
        assert_eq!(
            (&x.name, x.kind, x.parent, x.child, x.xyz, x.rpy, x.axis),
            (&y.name, y.kind, y.parent, y.child, y.xyz, y.rpy, y.axis)
        );
        assert_eq!(
            (x.friction, x.armature, x.limits, x.velocity_limit),
            (y.friction, y.armature, y.limits, y.velocity_limit),
            "{}",
            x.name
        );
    }
    assert_eq!(a.root_link, b.root_link);
    assert_eq!(a.end_effector, b.end_effector);
}

#[test]
fn the_written_ron_loads_as_the_same_model() {
    let files = [
        (
            "ur5.urdf",
            std::fs::read_to_string(workspace_root().join("models/ur5.urdf")).unwrap(),
        ),
        (
            "panda.urdf",
            std::fs::read_to_string(workspace_root().join("models/panda.urdf")).unwrap(),
        ),
        ("merge.urdf", MERGE.to_string()),
        ("features.urdf", FEATURES.to_string()),
    ];
    for (name, text) in files {
        let direct = Model::parse(&text, name).unwrap_or_else(|e| panic!("{e}"));
        let written = urdf::import(&text, name, &urdf::ImportOptions::default())
            .unwrap()
            .to_ron();
        assert!(written.starts_with("// Imported from "), "{written}");
        let back =
            Model::parse(&written, "written.ron").unwrap_or_else(|e| panic!("{e}\n{written}"));
        assert_same_model(&direct, &back);
    }
}

#[test]
fn the_snapping_tolerance_notes_quarter_turns_written_with_few_digits() {
    // The UR5 writes π/2 as 1.57079632679: cos of it is sin(π/2 − 1.57079632679) ≈ 4.9e-12,
    // twice in each of the two pitched joints; sin of it rounds to exactly 1.
    let m = load("models/ur5.urdf");
    let notes = m.snapped_rotations();
    let joints: Vec<&str> = notes.iter().map(|n| n.name.as_str()).collect();
    assert_eq!(joints, ["shoulder_lift_joint", "wrist_1_joint"]);
    #[allow(clippy::approx_constant)]
    let epsilon = FRAC_PI_2 - 1.57079632679;
    for n in &notes {
        assert_eq!(n.entries, 2);
        assert!(
            close(n.largest_change, epsilon, 1e-16),
            "{}",
            n.largest_change
        );
    }
    assert_eq!(
        notes[0].to_string(),
        "note: joint `shoulder_lift_joint`: 2 rotation entries within 1e-9 of 0/±1 snapped (largest change 4.9e-12)"
    );
    // The Panda writes the nearest f64 to π/2: the snap is rounding, not worth a note.
    assert!(load("models/panda.urdf").snapped_rotations().is_empty());
    // RON models too; and an angle 2.7e-8 off (7 digits) is beyond the tolerance.
    let ron = |angle: &str| {
        format!(
            r#"(name: "p", gravity: (0.0, 0.0, -9.81), links: [(name: "a"), (name: "b", mass: 1.0, com: (0.1, 0.0, 0.0))],
               joints: [(name: "j", parent: "a", child: "b", origin: (rpy: ({angle}, 0.0, 0.0)), axis: (0.0, 0.0, 1.0))],
               end_effector: (link: "b"))"#
        )
    };
    let snapped = Model::parse(&ron("1.5707963268"), "p.ron")
        .unwrap()
        .snapped_rotations();
    assert_eq!(snapped.len(), 1);
    assert_eq!(snapped[0].entries, 2);
    assert!(Model::parse(&ron("1.5707963"), "p.ron")
        .unwrap()
        .snapped_rotations()
        .is_empty());
}

#[test]
fn every_urdf_in_models_loads() {
    let mut count = 0;
    for entry in std::fs::read_dir(workspace_root().join("models")).unwrap() {
        let path = entry.unwrap().path();
        if path
            .extension()
            .is_some_and(|e| e.eq_ignore_ascii_case("urdf"))
        {
            Model::load(&path).unwrap_or_else(|e| panic!("{e}"));
            count += 1;
        }
    }
    assert_eq!(count, 2);
}

#[test]
fn a_robot_name_becomes_a_lower_case_snake_case_model_name() {
    let robot = |name: &str| {
        format!(
            r#"<robot name="{name}">
  <link name="base"/>
  <link name="bob"><inertial><origin xyz="0.4 0 0"/><mass value="0.5"/>
    <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
  <joint name="pivot" type="continuous"><parent link="base"/><child link="bob"/><axis xyz="0 0 1"/></joint>
</robot>
"#
        )
    };
    for (name, model) in [
        ("ur5", "ur5"),
        ("UR5e", "ur5e"),
        ("arm-2", "arm_2"),
        ("My Robot (v2)", "my_robot_v2"),
        ("2dof", "model_2dof"),
        ("", "model"),
        // `pendulum_mass_coriolis` would meet `pendulum`'s C names.
        ("pendulum_mass_coriolis", "pendulum_mass_coriolis_arm"),
    ] {
        let text = robot(name);
        assert_eq!(parse(&text).name, model, "robot `{name}`");
        let import = urdf::import(&text, "r.urdf", &urdf::ImportOptions::default()).unwrap();
        let noted = import.notes.iter().any(|n| {
            n.starts_with(&format!(
                "Model name: `{model}`, from the robot name `{name}`"
            ))
        });
        assert_eq!(noted, name != model, "robot `{name}`: {:?}", import.notes);
        // The written RON keeps the derived name.
        let back = Model::parse(&import.to_ron(), "r.ron").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(back.name, model);
    }
}

#[test]
fn the_build_api_takes_a_urdf_file() {
    let scratch = tempfile::tempdir().unwrap();
    let dir = scratch.path();
    let model = dir.join("Pendulum.URDF");
    std::fs::write(
        &model,
        r#"<robot name="urdf_pendulum">
  <link name="base"/>
  <link name="bob"><inertial><origin xyz="0.4 0 0"/><mass value="0.5"/>
    <inertia ixx="0" ixy="0" ixz="0" iyy="0" iyz="0" izz="0"/></inertial></link>
  <joint name="pivot" type="continuous"><parent link="base"/><child link="bob"/><axis xyz="0 0 1"/></joint>
</robot>
"#,
    )
    .unwrap();
    let written = arm_codegen::Build::new()
        .model(&model)
        .out_dir(dir)
        .quiet()
        .compile()
        .unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(written, [dir.join("urdf_pendulum.rs")]);
    let rust = std::fs::read_to_string(&written[0]).unwrap();
    assert!(
        rust.starts_with("// @generated by arm-codegen from "),
        "{rust}"
    );
    assert!(rust.contains("pub fn mass_matrix"));
}

/// The `.urdf` files of `dir`, relative to the workspace root (which becomes the current
/// directory, so that they open as named), sorted.
pub(crate) fn urdf_files(dir: &str) -> Vec<PathBuf> {
    std::env::set_current_dir(workspace_root()).unwrap();
    let dir = Path::new(dir);
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| dir.join(e.unwrap().file_name()))
        .filter(|p| p.extension().is_some_and(|e| e == "urdf"))
        .collect();
    files.sort();
    files
}

#[test]
fn every_refused_urdf_gives_located_messages() {
    let files = urdf_files("models/invalid/urdf");
    assert!(files.len() >= 20, "only {} files", files.len());
    let mut cases = Vec::new();
    for path in &files {
        let text = std::fs::read_to_string(path).unwrap();
        let first = text.lines().next().unwrap_or("");
        assert!(
            first.starts_with("<!-- Problem: "),
            "{}: the first line must say which problem the file contains",
            path.display()
        );
        let error = match Model::load(path) {
            Ok(_) => panic!(
                "{} loaded, but it is in models/invalid/urdf/",
                path.display()
            ),
            Err(e) => e,
        };
        let ModelError::Urdf {
            problems,
            path: shown,
        } = &error
        else {
            panic!(
                "{}: expected located URDF problems, got\n{error}",
                path.display()
            );
        };
        assert_eq!(shown, &path.display().to_string());
        assert!(!problems.is_empty());
        for p in problems {
            let line = text.lines().nth(p.line - 1).expect("the line exists");
            assert_eq!(p.source_line, line, "{}", path.display());
            assert!(
                p.column >= 1 && p.column <= line.chars().count() + 1,
                "{p:?}"
            );
            let start = p.message.chars().next().unwrap();
            assert!(!start.is_uppercase() && !p.message.ends_with('.'), "{p:?}");
        }
        let rendered = error.to_string();
        let (line, column) = error.location().unwrap();
        assert!(
            rendered.starts_with(&format!("error: {}:{line}:{column}: ", path.display())),
            "{rendered}"
        );
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let description = first
            .trim_start_matches("<!-- ")
            .trim_end_matches(" -->")
            .to_string();
        cases.push((name, description, rendered));
    }
    arm_tests::assert_snapshots!(cases);
}

#[test]
fn several_problems_are_reported_together() {
    std::env::set_current_dir(workspace_root()).unwrap();
    match Model::load("models/invalid/urdf/several_problems.urdf") {
        Err(ModelError::Urdf { problems, .. }) => assert_eq!(problems.len(), 3, "{problems:#?}"),
        other => panic!("expected URDF problems, got {other:?}"),
    }
}
