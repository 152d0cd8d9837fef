// make_golden: writes the golden vectors of the MCU test (platform/mcu/golden/)
// as a C++ source: fixed inputs and what the host build of the control core
// computes for them (inverse and forward kinematics, the joint motion, the
// three dynamics models, samples of the table-tennis motion, the four forms
// of the control law). Numbers are written as hexadecimal floating-point
// literals, so the MCU image gets the host's doubles bit for bit.
//
//   make_golden MOTION.csv GOLDEN.cpp MOTION.cpp
//   make_golden --motion MOTION.csv VMAX AMAX MOTION.cpp
//
// MOTION.cpp holds the motion's waypoints and limits alone (the table-tennis
// motion's 4 m/s and 10 g in the first form): the firmware images fly it,
// and link it without the golden data.
#include <array>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include "golden/golden_cases.hpp"

namespace golden = robotenis::mcu::golden;
using robotenis::DeltaKinematics;
using robotenis::Motion;
using robotenis::RobotParams;

namespace {

constexpr double kVmax_m_s = 4.0;  // the table-tennis motion's limits (its file's header)
constexpr double kAmax_m_s2 = 98.1;
constexpr double kSampleStep_s = 0.0137;  // trajectory samples, not a multiple of the tick
constexpr double kSampleMargin_s = 0.01;  // sampled a little before the start and past the end
constexpr int kRandomCases = 100;

using Point = std::array<double, 3>;

/// A reproducible uniform generator (Knuth's MMIX LCG): the inputs must not
/// depend on the host's standard library.
class Lcg {
 public:
  double uniform(double lo, double hi) {
    state_ = state_ * 6364136223846793005ULL + 1442695040888963407ULL;
    const double u = static_cast<double>(state_ >> 11) * 0x1.0p-53;
    return lo + (hi - lo) * u;
  }
  void fill(double (&a)[3], double lo, double hi) {
    for (double& v : a) v = uniform(lo, hi);
  }

 private:
  std::uint64_t state_ = 0x5DEECE66DULL;
};

class Writer {
 public:
  explicit Writer(FILE* f) : f_(f) {}
  void num(double v) { std::fprintf(f_, "%a, ", v); }
  void triple(const double (&a)[3]) {
    std::fputs("{", f_);
    for (double v : a) num(v);
    std::fputs("}, ", f_);
  }
  void code(std::uint8_t s) { std::fprintf(f_, "%u, ", static_cast<unsigned>(s)); }
  void text(const char* s) { std::fputs(s, f_); }
  void open(const char* type, const char* name) {
    std::fprintf(f_, "const %s %s[] __attribute__((section(\".replay_data\"))) = {\n", type, name);
  }
  void close(const char* count_name, std::size_t n) { std::fprintf(f_, "};\nconst int %s = %zu;\n\n", count_name, n); }

 private:
  FILE* f_;
};

bool read_waypoints(const char* path, std::vector<Point>& out) {
  std::ifstream in(path);
  std::string line;
  bool header = true;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (header) {
      header = false;
      continue;
    }
    Point p{};
    if (std::sscanf(line.c_str(), "%lf,%lf,%lf", &p[0], &p[1], &p[2]) != 3) return false;
    out.push_back(p);
  }
  return out.size() >= 2;
}

void write_ik(const DeltaKinematics& kin, Writer& w) {
  const double xs[] = {-0.3, -0.2, -0.1, 0.0, 0.1, 0.2, 0.3};
  const double zs[] = {0.6, 0.7, 0.8, 0.9};
  std::vector<golden::IkCase> cases;
  for (double x : xs)
    for (double y : xs)
      for (double z : zs) cases.push_back({{x, y, z}, 0, {}});
  // Outside the reach (above, below, aside) and one ordinary point.
  for (const Point& p : {Point{0, 0, 1.5}, Point{0, 0, 0.2}, Point{1.0, 0, 0.7}, Point{0.05, -0.04, 0.75}})
    cases.push_back({{p[0], p[1], p[2]}, 0, {}});
  w.open("IkCase", "kIkCases");
  for (golden::IkCase& c : cases) {
    golden::compute(kin, c);
    w.text("{");
    w.triple(c.p_m);
    w.code(c.status);
    w.triple(c.alpha_rad);
    w.text("},\n");
  }
  w.close("kIkCount", cases.size());
}

void write_fk(const DeltaKinematics& kin, Writer& w) {
  const double as[] = {-0.5, -0.2, 0.1, 0.4, 0.7, 1.0};
  std::vector<golden::FkCase> cases;
  for (double a1 : as)
    for (double a2 : as)
      for (double a3 : as) cases.push_back({{a1, a2, a3}, 0, {}});
  w.open("FkCase", "kFkCases");
  for (golden::FkCase& c : cases) {
    golden::compute(kin, c);
    w.text("{");
    w.triple(c.alpha_rad);
    w.code(c.status);
    w.triple(c.p_m);
    w.text("},\n");
  }
  w.close("kFkCount", cases.size());
}

/// A platform state in the workspace, up to 4 m/s and 10 g.
void random_state(Lcg& g, double (&p)[3], double (&v)[3], double (&a)[3]) {
  p[0] = g.uniform(-0.3, 0.3);
  p[1] = g.uniform(-0.3, 0.3);
  p[2] = g.uniform(0.6, 0.9);
  g.fill(v, -kVmax_m_s, kVmax_m_s);
  g.fill(a, -kAmax_m_s2, kAmax_m_s2);
}

void write_joint_motion(const DeltaKinematics& kin, Lcg& g, Writer& w) {
  w.open("JointMotionCase", "kJointMotionCases");
  for (int i = 0; i < kRandomCases; ++i) {
    golden::JointMotionCase c{};
    random_state(g, c.p_m, c.v_m_s, c.a_m_s2);
    golden::compute(kin, c);
    w.text("{");
    w.triple(c.p_m);
    w.triple(c.v_m_s);
    w.triple(c.a_m_s2);
    w.code(c.status);
    w.triple(c.alpha_rad);
    w.triple(c.alpha_dot_rad_s);
    w.triple(c.alpha_ddot_rad_s2);
    w.text("},\n");
  }
  w.close("kJointMotionCount", kRandomCases);
}

void write_dynamics(const DeltaKinematics& kin, const RobotParams& params, Lcg& g, Writer& w) {
  w.open("DynamicsCase", "kDynamicsCases");
  for (int i = 0; i < kRandomCases; ++i) {
    golden::DynamicsCase c{};
    random_state(g, c.p_m, c.v_m_s, c.a_m_s2);
    golden::compute(kin, params, c);
    w.text("{");
    w.triple(c.p_m);
    w.triple(c.v_m_s);
    w.triple(c.a_m_s2);
    w.text("{");
    for (std::uint8_t s : c.status) w.code(s);
    w.text("}, {");
    for (const auto& t : c.tau_Nm) w.triple(t);
    w.text("}, {");
    for (const auto& l : c.lambda) w.triple(l);
    w.text("}},\n");
  }
  w.close("kDynamicsCount", kRandomCases);
}

void write_motion(const std::vector<Point>& points, double v_max, double a_max, Writer& w) {
  w.text("const double kWaypoints[][3] = {\n");
  for (const Point& p : points) {
    const double a[3] = {p[0], p[1], p[2]};
    w.triple(a);
    w.text("\n");
  }
  w.text("};\nconst MotionSpec kMotion = {kWaypoints, ");
  w.text(std::to_string(points.size()).c_str());
  w.text(", ");
  w.num(v_max);
  w.num(a_max);
  w.text("};\n\n");
}

void write_durations(const Motion& motion, Writer& w) {
  w.text("const double kSegmentDurations_s[] __attribute__((section(\".replay_data\"))) = {\n");
  for (int i = 0; i < motion.segment_count(); ++i) w.num(motion.segment(i).duration_s());
  w.text("\n};\n\n");
}

void write_trajectory(const Motion& motion, Writer& w) {
  w.open("TrajectoryCase", "kTrajectoryCases");
  std::size_t n = 0;
  for (double t = -kSampleMargin_s; t < motion.duration_s() + kSampleMargin_s; t += kSampleStep_s, ++n) {
    golden::TrajectoryCase c{};
    c.t_s = t;
    golden::compute(motion, c);
    w.text("{");
    w.num(c.t_s);
    w.triple(c.p_m);
    w.triple(c.v_m_s);
    w.triple(c.a_m_s2);
    w.triple(c.j_m_s3);
    w.text("},\n");
  }
  w.close("kTrajectoryCount", n);
}

void write_control(const RobotParams& params, Lcg& g, Writer& w) {
  w.open("ControlCase", "kControlCases");
  for (int i = 0; i < kRandomCases; ++i) {
    golden::ControlCase c{};
    g.fill(c.alpha_d_rad, -0.5, 1.5);
    g.fill(c.alpha_dot_d_rad_s, -15.0, 15.0);
    g.fill(c.alpha_dot_ff_rad_s, -15.0, 15.0);
    g.fill(c.tau_d_Nm, -150.0, 150.0);
    g.fill(c.alpha_rad, -0.5, 1.5);
    g.fill(c.alpha_dot_rad_s, -15.0, 15.0);
    golden::compute(params, c);
    w.text("{");
    for (const auto* t :
         {&c.alpha_d_rad, &c.alpha_dot_d_rad_s, &c.alpha_dot_ff_rad_s, &c.tau_d_Nm, &c.alpha_rad, &c.alpha_dot_rad_s})
      w.triple(*t);
    w.text("{");
    for (const auto& r : c.velocity_ref_rad_s) w.triple(r);
    w.text("}, {");
    for (const auto& k : c.clamped) {
      w.text("{");
      for (std::uint8_t b : k) w.code(b);
      w.text("}, ");
    }
    w.text("}},\n");
  }
  w.close("kControlCount", kRandomCases);
}

FILE* open_source(const char* path) {
  FILE* f = std::fopen(path, "w");
  if (f == nullptr) {
    std::fprintf(stderr, "make_golden: cannot write '%s'\n", path);
    return nullptr;
  }
  std::fputs("// Generated by tools/mcu/make_golden from the host build: do not edit.\n", f);
  std::fputs("#include \"golden/golden_cases.hpp\"\n\nnamespace robotenis::mcu::golden {\n\n", f);
  return f;
}

bool close_source(FILE* f) {
  std::fputs("}  // namespace robotenis::mcu::golden\n", f);
  return std::fclose(f) == 0;
}

}  // namespace

/// make_golden --motion MOTION.csv VMAX AMAX MOTION.cpp
int motion_only(char** argv) {
  std::vector<Point> points;
  char* end_v = nullptr;
  char* end_a = nullptr;
  const double v_max = std::strtod(argv[3], &end_v);
  const double a_max = std::strtod(argv[4], &end_a);
  if (!read_waypoints(argv[2], points) || *end_v != '\0' || *end_a != '\0') {
    std::fprintf(stderr, "make_golden: bad motion '%s' or limits '%s' '%s'\n", argv[2], argv[3], argv[4]);
    return 2;
  }
  Motion motion;
  const golden::MotionSpec spec{reinterpret_cast<const double(*)[3]>(points.data()), static_cast<int>(points.size()),
                                v_max, a_max};
  if (!golden::build_motion(spec, motion).ok()) {
    std::fprintf(stderr, "make_golden: the motion of '%s' does not build\n", argv[2]);
    return 2;
  }
  FILE* m = open_source(argv[5]);
  if (m == nullptr) return 2;
  Writer wm(m);
  write_motion(points, v_max, a_max, wm);
  return close_source(m) ? 0 : 1;
}

int main(int argc, char** argv) {
  if (argc == 6 && std::string(argv[1]) == "--motion") return motion_only(argv);
  if (argc != 4) {
    std::fprintf(stderr, "usage: make_golden MOTION.csv GOLDEN.cpp MOTION.cpp\n");
    return 2;
  }
  std::vector<Point> points;
  if (!read_waypoints(argv[1], points)) {
    std::fprintf(stderr, "make_golden: cannot read the waypoints of '%s'\n", argv[1]);
    return 2;
  }
  const RobotParams params{};
  const DeltaKinematics kin(params);
  Motion motion;
  const golden::MotionSpec spec{reinterpret_cast<const double(*)[3]>(points.data()), static_cast<int>(points.size()),
                                kVmax_m_s, kAmax_m_s2};
  if (!golden::build_motion(spec, motion).ok()) {
    std::fprintf(stderr, "make_golden: the motion of '%s' does not build\n", argv[1]);
    return 2;
  }
  FILE* f = open_source(argv[2]);
  FILE* m = open_source(argv[3]);
  if (f == nullptr || m == nullptr) return 2;
  Writer w(f);
  Lcg g;
  write_ik(kin, w);
  write_fk(kin, w);
  write_joint_motion(kin, g, w);
  write_dynamics(kin, params, g, w);
  write_durations(motion, w);
  write_trajectory(motion, w);
  write_control(params, g, w);
  Writer wm(m);
  write_motion(points, kVmax_m_s, kAmax_m_s2, wm);
  return close_source(f) && close_source(m) ? 0 : 1;
}
