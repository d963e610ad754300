// Pinocchio's joint-torque regressor on casadi::SX, generated as C: the peer of armgen's
// symbolic regressor Y (bench/peers/regressor_ops.sh builds and runs this, then counts the
// generated C's operations).
//
//   regressor_casadi MODEL.txt NAME OUT_DIR [STATE.txt]
//
// MODEL.txt is written by bench/peers/regressor_model.py from Pinocchio's own URDF parser (one
// `joint` line per joint of a fixed-base chain or tree, see that script). Writes
// OUT_DIR/regressor_NAME.c, the casadi Function `regressor_NAME`: input x = [q | qd | qdd]
// (3n), output Y(q, qd, qdd) row-major n x 10n (dense; Pinocchio's parameter order per body:
// m, mc_x, mc_y, mc_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz), with cse on. Prints one JSON line
// with n, casadi's instruction count and the time of each step.
// With STATE.txt (3n numbers), also evaluates the Function there and writes
// OUT_DIR/regressor_NAME_at_state.txt (the n x 10n values, one row a line), which the model
// script compares with Pinocchio's double regressor: the generated function is checked.
#include <casadi/casadi.hpp>
#include <pinocchio/autodiff/casadi.hpp>

#include <pinocchio/multibody.hpp>
#include <pinocchio/algorithm/regressor.hpp>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <string>
#include <vector>

namespace {

using SX = casadi::SX;
using SXModel = pinocchio::ModelTpl<SX>;
using SXVector = Eigen::Matrix<SX, Eigen::Dynamic, 1>;

[[noreturn]] void fail(const std::string &what) {
  std::fprintf(stderr, "regressor_casadi: %s\n", what.c_str());
  std::exit(2);
}

double seconds() {
  using clock = std::chrono::steady_clock;
  return std::chrono::duration<double>(clock::now().time_since_epoch()).count();
}

// A joint model from the exporter's type name and axis.
pinocchio::JointModel joint_of(const std::string &type, const Eigen::Vector3d &axis) {
  if (type == "RX") return pinocchio::JointModelRX();
  if (type == "RY") return pinocchio::JointModelRY();
  if (type == "RZ") return pinocchio::JointModelRZ();
  if (type == "RU") return pinocchio::JointModelRevoluteUnaligned(axis);
  if (type == "PX") return pinocchio::JointModelPX();
  if (type == "PY") return pinocchio::JointModelPY();
  if (type == "PZ") return pinocchio::JointModelPZ();
  if (type == "PU") return pinocchio::JointModelPrismaticUnaligned(axis);
  fail("unsupported joint type " + type);
}

// Line format (whitespace separated):
//   gravity gx gy gz
//   joint NAME TYPE PARENT px py pz R00 R01 R02 R10 R11 R12 R20 R21 R22 ax ay az pi0 .. pi9
// PARENT is the parent joint's index (0 = the fixed base), the placement is the joint's in its
// parent joint's frame, pi the body's ten dynamic parameters in Pinocchio's order.
pinocchio::Model read_model(const std::string &path) {
  std::ifstream in(path);
  if (!in) fail("cannot open " + path);
  pinocchio::Model model;
  bool gravity = false;
  std::string line;
  for (int line_no = 1; std::getline(in, line); ++line_no) {
    std::istringstream words(line);
    std::string key;
    if (!(words >> key)) continue;
    const std::string at = path + ":" + std::to_string(line_no);
    if (key == "gravity") {
      Eigen::Vector3d g;
      if (!(words >> g[0] >> g[1] >> g[2])) fail(at + ": expected three numbers");
      model.gravity = pinocchio::Motion(g, Eigen::Vector3d::Zero());
      gravity = true;
      continue;
    }
    if (key != "joint") fail(at + ": unknown line `" + key + "`");
    std::string name, type;
    std::size_t parent;
    double v[25];
    words >> name >> type >> parent;
    for (double &x : v) words >> x;
    if (!words) fail(at + ": expected NAME TYPE PARENT and 25 numbers");
    if (parent >= (std::size_t)model.njoints) fail(at + ": parent joint not defined yet");
    Eigen::Matrix3d rotation;
    rotation << v[3], v[4], v[5], v[6], v[7], v[8], v[9], v[10], v[11];
    const pinocchio::SE3 placement(rotation, Eigen::Vector3d(v[0], v[1], v[2]));
    const Eigen::Vector3d axis(v[12], v[13], v[14]);
    Eigen::Matrix<double, 10, 1> params;
    for (int k = 0; k < 10; ++k) params[k] = v[15 + k];
    const auto id = model.addJoint(parent, joint_of(type, axis), placement, name);
    model.appendBodyToJoint(id, pinocchio::Inertia::FromDynamicParameters(params),
                            pinocchio::SE3::Identity());
  }
  // A model built with addJoint has zero gravity: the file must say it.
  if (!gravity) fail(path + ": no gravity line");
  if (model.nq != model.nv) fail(path + ": nq != nv");
  return model;
}

// The regressor as an SX expression of x = [q | qd | qdd], densified, row-major.
SX regressor_expression(const pinocchio::Model &model, const SX &x) {
  const int n = model.nv;
  SXModel sx_model = model.cast<SX>();
  SXModel::Data data(sx_model);
  SXVector q(n), qd(n), qdd(n);
  for (int i = 0; i < n; ++i) {
    q[i] = x(i);
    qd[i] = x(n + i);
    qdd[i] = x(2 * n + i);
  }
  pinocchio::computeJointTorqueRegressor(sx_model, data, q, qd, qdd);
  std::vector<SX> entries;
  for (int r = 0; r < data.jointTorqueRegressor.rows(); ++r)
    for (int c = 0; c < data.jointTorqueRegressor.cols(); ++c)
      entries.push_back(data.jointTorqueRegressor(r, c));
  return SX::densify(SX::vertcat(entries));
}

void write_at_state(const casadi::Function &f, const std::string &state_path, int n,
                    const std::string &out_path) {
  std::ifstream in(state_path);
  std::vector<double> x(3 * n);
  for (double &v : x) in >> v;
  if (!in) fail(state_path + ": expected " + std::to_string(3 * n) + " numbers");
  const std::vector<double> y = std::vector<double>(f(casadi::DM(x)).at(0));
  std::ofstream out(out_path);
  out << std::setprecision(17);
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < 10 * n; ++c) out << (c ? " " : "") << y[r * 10 * n + c];
    out << "\n";
  }
}

}  // namespace

int main(int argc, char **argv) {
  if (argc != 4 && argc != 5) {
    std::fprintf(stderr, "usage: %s MODEL.txt NAME OUT_DIR [STATE.txt]\n", argv[0]);
    return 2;
  }
  const std::string name = argv[2], dir = argv[3], tag = "regressor_" + std::string(argv[2]);
  const pinocchio::Model model = read_model(argv[1]);
  const int n = model.nv;
  const double t0 = seconds();
  const SX x = SX::sym("x", 3 * n);
  const SX y = regressor_expression(model, x);
  const double t1 = seconds();
  const casadi::Function f(tag, {x}, {y}, casadi::Dict{{"cse", true}});
  const double t2 = seconds();
  casadi::CodeGenerator gen(tag + ".c", casadi::Dict{{"with_header", false},
                                                     {"casadi_real", "double"},
                                                     {"casadi_int", "long long int"}});
  gen.add(f);
  gen.generate(dir + "/");
  const double t3 = seconds();
  if (argc == 5) write_at_state(f, argv[4], n, dir + "/" + tag + "_at_state.txt");
  std::printf("{\"model\": \"%s\", \"n\": %d, \"outputs\": %lld, \"n_instructions\": %lld, "
              "\"t_expression_s\": %.3f, \"t_function_s\": %.3f, \"t_codegen_s\": %.3f, "
              "\"pinocchio\": \"%s\", \"casadi\": \"%s\"}\n",
              name.c_str(), n, (long long)y.numel(), (long long)f.n_instructions(), t1 - t0,
              t2 - t1, t3 - t2, PINOCCHIO_VERSION, casadi::CasadiMeta::version());
  return 0;
}
