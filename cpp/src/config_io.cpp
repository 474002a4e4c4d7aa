#include "freecover/config_io.hpp"

#include <cstdio>
#include <fstream>
#include <functional>
#include <map>
#include <sstream>
#include <vector>

namespace freecover {

namespace {

constexpr const char* kHeader = "# freecover planner config v1";

std::string number(double x) {
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", x);
  return text;
}

std::string numbers(const Eigen::VectorXd& v) {
  std::string out;
  for (Eigen::Index i = 0; i < v.size(); ++i) out += (i ? " " : "") + number(v[i]);
  return out;
}

std::string transform(const Eigen::Isometry3d& t) {
  const Eigen::Matrix4d m = t.matrix();
  return numbers(Eigen::Map<const Eigen::VectorXd>(Eigen::Matrix4d(m.transpose()).data(), 16));
}

void write_robot(std::ostringstream& out, const RobotModel& robot) {
  if (!robot.builtin_name().empty()) {
    out << "robot.builtin " << robot.builtin_name() << "\n";
  } else {
    std::vector<std::string> lines;
    std::istringstream xml(robot.urdf());
    for (std::string line; std::getline(xml, line);) lines.push_back(line);
    out << "robot.urdf " << robot.base_link() << " " << robot.tip_link() << " " << lines.size() << "\n";
    for (const std::string& line : lines) out << line << "\n";
  }
  const JointLimits& l = robot.limits();
  out << "robot.limits.lower " << numbers(l.lower) << "\n"
      << "robot.limits.upper " << numbers(l.upper) << "\n"
      << "robot.limits.velocity " << numbers(l.velocity) << "\n"
      << "robot.limits.acceleration " << numbers(l.acceleration) << "\n"
      << "robot.limits.jerk " << numbers(l.jerk) << "\n";
}

/// A collision body as `KEY NAME KIND POSE(16) SIZES...`; a mesh adds `NV NF` and NV vertex and NF face lines.
void write_body(std::ostringstream& out, const std::string& key, const CollisionBody& b) {
  const CollisionShape& s = b.shape;
  out << key << " " << b.name << " " << to_string(s.kind) << " " << transform(b.pose);
  switch (s.kind) {
    case CollisionShape::Kind::Box: out << " " << numbers(s.box) << "\n"; return;
    case CollisionShape::Kind::Sphere: out << " " << number(s.radius) << "\n"; return;
    case CollisionShape::Kind::Cylinder:
    case CollisionShape::Kind::Capsule: out << " " << number(s.radius) << " " << number(s.length) << "\n"; return;
    case CollisionShape::Kind::Mesh: break;
  }
  out << " " << s.vertices.rows() << " " << s.faces.rows() << "\n";
  for (Eigen::Index i = 0; i < s.vertices.rows(); ++i) out << numbers(s.vertices.row(i).transpose()) << "\n";
  for (Eigen::Index i = 0; i < s.faces.rows(); ++i) out << s.faces(i, 0) << " " << s.faces(i, 1) << " " << s.faces(i, 2) << "\n";
}

void write_collision(std::ostringstream& out, const CollisionOptions& c) {
  out << "collision.enabled " << (c.enabled ? 1 : 0) << "\n"
      << "collision.clearance " << number(c.clearance) << "\n"
      << "collision.self " << (c.self ? 1 : 0) << "\n"
      << "collision.margin " << number(c.margin) << "\n";
  for (const auto& [a, b] : c.allowed_pairs) out << "collision.allowed_pair " << a << " " << b << "\n";
  if (!c.urdf_dir.empty()) out << "collision.urdf_dir " << c.urdf_dir << "\n";
  for (const std::string& dir : c.package_dirs) out << "collision.package_dir " << dir << "\n";
  if (c.tool_body) write_body(out, "collision.tool_body", *c.tool_body);
  for (const CollisionBody& o : c.obstacles) write_body(out, "collision.obstacle", o);
}

/// One parsed line: its number, key and values, with conversions that name the line and key.
struct Line {
  std::string source;
  int number = 0;
  std::string key;
  std::vector<std::string> values;

  [[noreturn]] void fail(const std::string& what) const {
    throw InvalidInputError(source + ":" + std::to_string(number) + ": " + key + ": " + what);
  }
  const std::string& word() const {
    if (values.size() != 1) fail("expected one value, got " + std::to_string(values.size()));
    return values[0];
  }
  double real(size_t i = 0) const {
    if (i >= values.size()) fail("missing value " + std::to_string(i + 1));
    char* end = nullptr;
    const double x = std::strtod(values[i].c_str(), &end);
    if (end == values[i].c_str() || *end != '\0') fail("'" + values[i] + "' is not a number");
    return x;
  }
  double scalar() const {
    word();
    return real();
  }
  Eigen::VectorXd vector() const {
    Eigen::VectorXd v(values.size());
    for (size_t i = 0; i < values.size(); ++i) v[static_cast<Eigen::Index>(i)] = real(i);
    return v;
  }
  Eigen::Isometry3d transform() const {
    if (values.size() != 16) fail("expected 16 numbers (a 4x4 matrix, row by row), got " + std::to_string(values.size()));
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) m(r, c) = real(static_cast<size_t>(4 * r + c));
    Eigen::Isometry3d t;
    t.matrix() = m;
    return t;
  }
  template <class F>
  auto parsed(F&& from_string) const {
    try {
      return from_string(word());
    } catch (const InvalidInputError& e) {
      fail(e.what());
    }
  }
};

using Setter = std::function<void(PlannerConfig&, const Line&)>;

/// Every key but the robot's, with how it sets the config.
const std::map<std::string, Setter>& setters() {
  static const std::map<std::string, Setter> table = {
      {"tool", [](PlannerConfig& c, const Line& l) { c.tool = l.transform(); }},
      {"start", [](PlannerConfig& c, const Line& l) { c.start = l.vector(); }},
      {"mesh_pose", [](PlannerConfig& c, const Line& l) { c.mesh_pose = l.transform(); }},
      {"surface_type", [](PlannerConfig& c, const Line& l) { c.surface_type = l.parsed(surface_type_from_string); }},
      {"surface_frame", [](PlannerConfig& c, const Line& l) { c.surface_frame = l.transform(); }},
      {"tool_side", [](PlannerConfig& c, const Line& l) { c.tool_side = l.parsed(tool_side_from_string); }},
      {"task.offset", [](PlannerConfig& c, const Line& l) { c.task.offset = l.scalar(); }},
      {"task.max_angle", [](PlannerConfig& c, const Line& l) { c.task.max_angle = l.scalar(); }},
      {"task.offset_tolerance", [](PlannerConfig& c, const Line& l) { c.task.offset_tolerance = l.scalar(); }},
      {"du", [](PlannerConfig& c, const Line& l) { c.du = l.scalar(); }},
      {"dv", [](PlannerConfig& c, const Line& l) { c.dv = l.scalar(); }},
      {"pattern.kind", [](PlannerConfig& c, const Line& l) { c.pattern.kind = l.parsed(pattern_kind_from_string); }},
      {"pattern.spacing", [](PlannerConfig& c, const Line& l) { c.pattern.spacing = l.scalar(); }},
      {"pattern.direction",
       [](PlannerConfig& c, const Line& l) {
         if (l.word() == "auto") c.pattern.direction.reset();
         else c.pattern.direction = l.scalar();
       }},
      {"pattern.direction_step", [](PlannerConfig& c, const Line& l) { c.pattern.direction_step = l.scalar(); }},
      {"speed", [](PlannerConfig& c, const Line& l) { c.speed = l.scalar(); }},
      {"feasibility.step", [](PlannerConfig& c, const Line& l) { c.feasibility.step = l.scalar(); }},
      {"feasibility.seed",
       [](PlannerConfig& c, const Line& l) {
         try {
           c.feasibility.seed = std::stoull(l.word());
         } catch (const std::exception&) {
           l.fail("'" + l.word() + "' is not a non-negative integer");
         }
       }},
      {"feasibility.max_jcells_per_pair",
       [](PlannerConfig& c, const Line& l) { c.feasibility.max_jcells_per_pair = static_cast<std::int64_t>(l.scalar()); }},
      {"feasibility.max_jcells_per_edge",
       [](PlannerConfig& c, const Line& l) { c.feasibility.max_jcells_per_edge = static_cast<std::int64_t>(l.scalar()); }},
      {"feasibility.variant",
       [](PlannerConfig& c, const Line& l) { c.feasibility.variant = l.parsed(search_variant_from_string); }},
      {"feasibility.eight_neighbours",
       [](PlannerConfig& c, const Line& l) { c.feasibility.eight_neighbours = l.scalar() != 0.0; }},
      {"path.epsilon", [](PlannerConfig& c, const Line& l) { c.path.epsilon = l.scalar(); }},
      {"path.max_smoothing_rounds",
       [](PlannerConfig& c, const Line& l) { c.path.max_smoothing_rounds = static_cast<int>(l.scalar()); }},
      {"path.smoothing_window",
       [](PlannerConfig& c, const Line& l) { c.path.smoothing_window = static_cast<int>(l.scalar()); }},
      {"path.roll", [](PlannerConfig& c, const Line& l) { c.path.roll = l.parsed(tool_roll_from_string); }},
      {"path.max_joint_step", [](PlannerConfig& c, const Line& l) { c.path.max_joint_step = l.scalar(); }},
      {"timing.sample_period", [](PlannerConfig& c, const Line& l) { c.timing.sample_period = l.scalar(); }},
      {"task.allow_uncovered", [](PlannerConfig& c, const Line& l) { c.allow_uncovered = l.scalar() != 0.0; }},
      {"collision.enabled", [](PlannerConfig& c, const Line& l) { c.collision.enabled = l.scalar() != 0.0; }},
      {"collision.clearance", [](PlannerConfig& c, const Line& l) { c.collision.clearance = l.scalar(); }},
      {"collision.self", [](PlannerConfig& c, const Line& l) { c.collision.self = l.scalar() != 0.0; }},
      {"collision.margin", [](PlannerConfig& c, const Line& l) { c.collision.margin = l.scalar(); }},
      {"collision.allowed_pair",
       [](PlannerConfig& c, const Line& l) {
         if (l.values.size() != 2) l.fail("expected two body or link names");
         c.collision.allowed_pairs.emplace_back(l.values[0], l.values[1]);
       }},
      {"collision.urdf_dir", [](PlannerConfig& c, const Line& l) { c.collision.urdf_dir = l.word(); }},
      {"collision.package_dir", [](PlannerConfig& c, const Line& l) { c.collision.package_dirs.push_back(l.word()); }},
      {"spray.profile", [](PlannerConfig& c, const Line& l) { c.spray.profile = l.parsed(spray_profile_from_string); }},
      {"spray.width", [](PlannerConfig& c, const Line& l) { c.spray.width = l.scalar(); }},
      {"spray.aspect", [](PlannerConfig& c, const Line& l) { c.spray.aspect = l.scalar(); }},
      {"spray.beta", [](PlannerConfig& c, const Line& l) { c.spray.beta = l.scalar(); }},
      {"spray.flow", [](PlannerConfig& c, const Line& l) { c.spray.flow = l.scalar(); }},
      {"spray.overshoot", [](PlannerConfig& c, const Line& l) { c.spray.overshoot = l.scalar(); }},
  };
  return table;
}

Line split(const std::string& text, const std::string& source, int number) {
  Line line{source, number, "", {}};
  std::istringstream words(text);
  words >> line.key;
  for (std::string w; words >> w;) line.values.push_back(w);
  return line;
}

/// The robot lines: `robot.builtin NAME` or `robot.urdf BASE TIP N` and N lines of XML.
RobotModel read_robot(const Line& line, const std::vector<std::string>& lines, size_t& next) {
  if (line.key == "robot.builtin") {
    try {
      return RobotModel::builtin(line.word());
    } catch (const Error& e) {
      line.fail(e.what());
    }
  }
  if (line.values.size() != 3) line.fail("expected BASE_LINK TIP_LINK LINE_COUNT");
  const auto count = static_cast<size_t>(line.real(2));
  if (next + count > lines.size()) line.fail("the file ends inside the URDF");
  std::string xml;
  for (size_t i = 0; i < count; ++i) xml += lines[next++] + "\n";
  try {
    return RobotModel::from_urdf_string(xml, line.values[0], line.values[1]);
  } catch (const Error& e) {
    line.fail(e.what());
  }
}

/// A body line written by write_body, and for a mesh its vertex and face lines.
CollisionBody read_body(const Line& line, const std::vector<std::string>& lines, size_t& next) {
  if (line.values.size() < 18) line.fail("expected NAME KIND, a 4x4 pose and the sizes");
  CollisionBody body;
  body.name = line.values[0];
  Line pose = line;
  pose.values.assign(line.values.begin() + 2, line.values.begin() + 18);
  body.pose = pose.transform();
  const std::string& kind = line.values[1];
  try {
    if (kind == "box") body.shape = CollisionShape::make_box({line.real(18), line.real(19), line.real(20)});
    else if (kind == "sphere") body.shape = CollisionShape::make_sphere(line.real(18));
    else if (kind == "cylinder") body.shape = CollisionShape::make_cylinder(line.real(18), line.real(19));
    else if (kind == "capsule") body.shape = CollisionShape::make_capsule(line.real(18), line.real(19));
    else if (kind != "mesh") line.fail("unknown shape '" + kind + "' (box, sphere, cylinder, capsule, mesh)");
  } catch (const Error& e) {
    line.fail(e.what());
  }
  if (kind != "mesh") return body;
  const auto nv = static_cast<size_t>(line.real(18)), nf = static_cast<size_t>(line.real(19));
  if (next + nv + nf > lines.size()) line.fail("the file ends inside the mesh");
  Vertices v(static_cast<Eigen::Index>(nv), 3);
  Faces f(static_cast<Eigen::Index>(nf), 3);
  for (size_t i = 0; i < nv; ++i) {
    const Line row = split(line.key + " " + lines[next++], line.source, line.number);
    for (int k = 0; k < 3; ++k) v(static_cast<Eigen::Index>(i), k) = row.real(static_cast<size_t>(k));
  }
  for (size_t i = 0; i < nf; ++i) {
    const Line row = split(line.key + " " + lines[next++], line.source, line.number);
    for (int k = 0; k < 3; ++k) f(static_cast<Eigen::Index>(i), k) = static_cast<int>(row.real(static_cast<size_t>(k)));
  }
  try {
    body.shape = CollisionShape::make_mesh(std::move(v), std::move(f));
  } catch (const Error& e) {
    line.fail(e.what());
  }
  return body;
}

void apply_limits(RobotModel& robot, const std::map<std::string, Line>& limit_lines) {
  JointLimits limits = robot.limits();
  const std::pair<const char*, Eigen::VectorXd*> fields[] = {
      {"robot.limits.lower", &limits.lower},         {"robot.limits.upper", &limits.upper},
      {"robot.limits.velocity", &limits.velocity},   {"robot.limits.acceleration", &limits.acceleration},
      {"robot.limits.jerk", &limits.jerk}};
  for (const auto& [key, field] : fields) {
    const auto it = limit_lines.find(key);
    if (it == limit_lines.end()) continue;
    *field = it->second.vector();
    if (field->size() != robot.dof())
      it->second.fail("expected " + std::to_string(robot.dof()) + " values, got " + std::to_string(field->size()));
  }
  try {
    robot.set_limits(limits);
  } catch (const InvalidInputError& e) {
    limit_lines.begin()->second.fail(e.what());
  }
}

}  // namespace

std::string config_to_text(const PlannerConfig& c) {
  std::ostringstream out;
  out << kHeader << "\n";
  write_robot(out, c.robot);
  out << "tool " << transform(c.tool) << "\n"
      << "start " << numbers(c.start) << "\n"
      << "mesh_pose " << transform(c.mesh_pose) << "\n"
      << "surface_type " << to_string(c.surface_type) << "\n"
      << "surface_frame " << transform(c.surface_frame) << "\n"
      << "tool_side " << to_string(c.tool_side) << "\n"
      << "task.offset " << number(c.task.offset) << "\n"
      << "task.max_angle " << number(c.task.max_angle) << "\n"
      << "task.offset_tolerance " << number(c.task.offset_tolerance) << "\n"
      << "du " << number(c.du) << "\n"
      << "dv " << number(c.dv) << "\n"
      << "pattern.kind " << to_string(c.pattern.kind) << "\n"
      << "pattern.spacing " << number(c.pattern.spacing) << "\n"
      << "pattern.direction " << (c.pattern.direction ? number(*c.pattern.direction) : "auto") << "\n"
      << "pattern.direction_step " << number(c.pattern.direction_step) << "\n"
      << "speed " << number(c.speed) << "\n"
      << "feasibility.step " << number(c.feasibility.step) << "\n"
      << "feasibility.seed " << c.feasibility.seed << "\n"
      << "feasibility.max_jcells_per_pair " << c.feasibility.max_jcells_per_pair << "\n"
      << "feasibility.max_jcells_per_edge " << c.feasibility.max_jcells_per_edge << "\n"
      << "feasibility.variant " << to_string(c.feasibility.variant) << "\n"
      << "feasibility.eight_neighbours " << (c.feasibility.eight_neighbours ? 1 : 0) << "\n"
      << "path.epsilon " << number(c.path.epsilon) << "\n"
      << "path.max_smoothing_rounds " << c.path.max_smoothing_rounds << "\n"
      << "path.smoothing_window " << c.path.smoothing_window << "\n"
      << "path.roll " << to_string(c.path.roll) << "\n"
      << "path.max_joint_step " << number(c.path.max_joint_step) << "\n"
      << "timing.sample_period " << number(c.timing.sample_period) << "\n"
      << "task.allow_uncovered " << (c.allow_uncovered ? 1 : 0) << "\n"
      << "spray.profile " << to_string(c.spray.profile) << "\n"
      << "spray.width " << number(c.spray.width) << "\n"
      << "spray.aspect " << number(c.spray.aspect) << "\n"
      << "spray.beta " << number(c.spray.beta) << "\n"
      << "spray.flow " << number(c.spray.flow) << "\n"
      << "spray.overshoot " << number(c.spray.overshoot) << "\n";
  write_collision(out, c.collision);
  return out.str();
}

PlannerConfig config_from_text(const std::string& text, const std::string& source) {
  std::vector<std::string> lines;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  if (lines.empty() || lines[0] != kHeader)
    throw InvalidInputError(source + ":1: not a freecover planner config (expected '" + kHeader + "')");

  PlannerConfig config;
  std::map<std::string, Line> limit_lines;
  for (size_t next = 1; next < lines.size();) {
    const int number = static_cast<int>(next) + 1;
    const Line line = split(lines[next++], source, number);
    if (line.key.empty() || line.key[0] == '#') continue;
    if (line.key == "robot.builtin" || line.key == "robot.urdf") {
      config.robot = read_robot(line, lines, next);
    } else if (line.key == "collision.obstacle") {
      config.collision.obstacles.push_back(read_body(line, lines, next));
    } else if (line.key == "collision.tool_body") {
      config.collision.tool_body = read_body(line, lines, next);
    } else if (line.key.rfind("robot.limits.", 0) == 0) {
      limit_lines.emplace(line.key, line);
    } else if (const auto it = setters().find(line.key); it != setters().end()) {
      it->second(config, line);
    } else {
      line.fail("unknown key");
    }
  }
  if (!limit_lines.empty()) apply_limits(config.robot, limit_lines);
  return config;
}

void save_config(const PlannerConfig& config, const std::string& path) {
  std::ofstream out(path, std::ios::binary);
  out << config_to_text(config);
  if (!out) throw InvalidInputError("cannot write planner config '" + path + "'");
}

PlannerConfig load_config(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InvalidInputError("cannot read planner config '" + path + "'");
  std::ostringstream text;
  text << in.rdbuf();
  return config_from_text(text.str(), path);
}

}  // namespace freecover
