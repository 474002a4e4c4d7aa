// The arm's collision bodies from a URDF's <collision> elements; meshes read with CGAL's readers, which the
// core already links (the URDF is parsed in C++, so a cell controller needs no Python to load them).
#include "freecover/collision/collision_world.hpp"

#include "collision/link_anchors.hpp"

#include "freecover/error.hpp"

#include <CGAL/IO/polygon_soup_io.h>
#include <CGAL/Simple_cartesian.h>
#include <urdf_parser/urdf_parser.h>

#include <filesystem>

namespace freecover {

namespace {

namespace fs = std::filesystem;
using Point = CGAL::Simple_cartesian<double>::Point_3;

bool starts_with(const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; }

/// A triangle mesh read with CGAL (polygons fanned into triangles), scaled per axis, in metres.
CollisionShape read_mesh(const std::string& path, const Eigen::Vector3d& scale, const std::string& link) {
  std::vector<Point> points;
  std::vector<std::vector<std::size_t>> polygons;
  bool ok = false;
  try {
    ok = CGAL::IO::read_polygon_soup(path, points, polygons);
  } catch (const std::exception&) {
    ok = false;
  }
  if (!ok || polygons.empty())
    throw RobotModelError("link '" + link + "': cannot read collision mesh '" + path +
                          "' (readable: STL, OBJ, OFF, PLY)");
  Vertices v(static_cast<Eigen::Index>(points.size()), 3);
  for (std::size_t i = 0; i < points.size(); ++i)
    v.row(static_cast<Eigen::Index>(i)) << scale.x() * points[i].x(), scale.y() * points[i].y(), scale.z() * points[i].z();
  std::vector<Eigen::Vector3i> triangles;
  for (const auto& polygon : polygons)
    for (std::size_t k = 1; k + 1 < polygon.size(); ++k)
      triangles.emplace_back(static_cast<int>(polygon[0]), static_cast<int>(polygon[k]), static_cast<int>(polygon[k + 1]));
  Faces f(static_cast<Eigen::Index>(triangles.size()), 3);
  for (std::size_t i = 0; i < triangles.size(); ++i) f.row(static_cast<Eigen::Index>(i)) = triangles[i].transpose();
  CollisionShape shape;
  shape.kind = CollisionShape::Kind::Mesh;
  shape.vertices = std::move(v);
  shape.faces = std::move(f);  // not validate_mesh(): collision meshes may carry slivers, FCL does not mind
  return shape;
}

CollisionShape shape_of(const urdf::Geometry& geometry, const std::string& link, const std::string& urdf_dir,
                        const std::vector<std::string>& package_dirs) {
  try {
    switch (geometry.type) {
      case urdf::Geometry::BOX: {
        const auto& box = static_cast<const urdf::Box&>(geometry);
        return CollisionShape::make_box({box.dim.x, box.dim.y, box.dim.z});
      }
      case urdf::Geometry::SPHERE:
        return CollisionShape::make_sphere(static_cast<const urdf::Sphere&>(geometry).radius);
      case urdf::Geometry::CYLINDER: {
        const auto& cylinder = static_cast<const urdf::Cylinder&>(geometry);
        return CollisionShape::make_cylinder(cylinder.radius, cylinder.length);
      }
      case urdf::Geometry::MESH: break;
    }
  } catch (const InvalidInputError& e) {
    throw RobotModelError("link '" + link + "': collision geometry: " + e.what());
  }
  const auto& mesh = static_cast<const urdf::Mesh&>(geometry);
  std::string path;
  try {
    path = resolve_mesh_path(mesh.filename, urdf_dir, package_dirs);
  } catch (const RobotModelError& e) {
    throw RobotModelError("link '" + link + "': " + e.what());
  }
  return read_mesh(path, {mesh.scale.x, mesh.scale.y, mesh.scale.z}, link);
}

}  // namespace

std::string resolve_mesh_path(const std::string& uri, const std::string& urdf_dir,
                              const std::vector<std::string>& package_dirs) {
  std::vector<fs::path> candidates;
  if (starts_with(uri, "package://")) {
    const std::string rest = uri.substr(10);
    const auto slash = rest.find('/');
    const std::string package = rest.substr(0, slash);
    const std::string inside = slash == std::string::npos ? "" : rest.substr(slash + 1);
    for (const std::string& dir : package_dirs) {
      candidates.push_back(fs::path(dir) / package / inside);
      if (fs::path(dir).filename() == package || fs::path(dir).parent_path().filename() == package)
        candidates.push_back(fs::path(dir) / inside);
    }
    if (!urdf_dir.empty()) {  // the URDF inside its own package (PKG/urdf/robot.urdf) or in a sibling's
      const fs::path parent = fs::path(urdf_dir).parent_path();
      if (parent.filename() == package) candidates.push_back(parent / inside);
      candidates.push_back(parent.parent_path() / package / inside);
    }
  } else {
    const std::string name = starts_with(uri, "file://") ? uri.substr(7) : uri;
    if (fs::path(name).is_absolute()) {
      candidates.push_back(name);
    } else {
      if (!urdf_dir.empty()) candidates.push_back(fs::path(urdf_dir) / name);
      for (const std::string& dir : package_dirs) candidates.push_back(fs::path(dir) / name);
      if (urdf_dir.empty() && package_dirs.empty()) candidates.push_back(name);
    }
  }
  std::string tried;
  for (const fs::path& p : candidates) {
    std::error_code ec;
    if (fs::is_regular_file(p, ec)) return p.lexically_normal().string();
    tried += (tried.empty() ? "" : ", ") + p.lexically_normal().string();
  }
  if (candidates.empty())
    throw RobotModelError("collision mesh '" + uri + "' not found: no robot.package_dirs given to look in");
  throw RobotModelError("collision mesh '" + uri + "' not found (tried " + tried + "; set robot.package_dirs)");
}

std::vector<std::pair<std::string, CollisionBody>> urdf_collision_bodies(const RobotModel& robot,
                                                                         const std::string& urdf_dir,
                                                                         const std::vector<std::string>& package_dirs) {
  const urdf::ModelInterfaceSharedPtr model = urdf::parseURDF(robot.urdf());
  if (!model) throw RobotModelError("URDF of robot '" + robot.name() + "' cannot be parsed for its collision elements");
  std::vector<urdf::LinkSharedPtr> links;
  model->getLinks(links);
  std::sort(links.begin(), links.end(), [](const auto& a, const auto& b) { return a->name < b->name; });
  std::vector<std::pair<std::string, CollisionBody>> bodies;
  for (const urdf::LinkSharedPtr& link : links) {
    int count = 0;
    for (const urdf::CollisionSharedPtr& collision : link->collision_array) {
      if (!collision || !collision->geometry) continue;
      CollisionBody body;
      body.name = count == 0 ? link->name : link->name + "#" + std::to_string(count);
      body.shape = shape_of(*collision->geometry, link->name, urdf_dir, package_dirs);
      body.pose = detail::to_isometry(collision->origin);
      bodies.emplace_back(link->name, std::move(body));
      ++count;
    }
  }
  return bodies;
}

}  // namespace freecover
