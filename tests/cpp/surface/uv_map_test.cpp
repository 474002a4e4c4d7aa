#include "surface/analytic_surfaces.hpp"

#include <freecover/error.hpp>
#include <freecover/surface/uv_map.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

namespace freecover {
namespace {

using testing::AnalyticSurface;

struct Case {
  const char* name;
  AnalyticSurface (*make)();
};

AnalyticSurface make_sine() { return testing::extruded_sine(); }
AnalyticSurface make_cylinder() { return testing::cylinder(); }
AnalyticSurface make_full_cylinder() { return testing::cylinder(2 * testing::kPi, 64, 20); }
AnalyticSurface make_cone() { return testing::cone(); }
AnalyticSurface make_bell() { return testing::bell(); }
AnalyticSurface make_l_wall() { return testing::l_wall(); }

class AnalyticUvMap : public ::testing::TestWithParam<Case> {};

/// Largest |u error| and |v error| over the vertices, m.
Eigen::Vector2d max_uv_error(const UvMap& map, const AnalyticSurface& s) {
  Eigen::Vector2d worst = Eigen::Vector2d::Zero();
  for (Eigen::Index v = 0; v < s.uv.rows(); ++v) {
    Eigen::Vector2d got = map.vertex_uv.row(v).transpose();
    // On a full revolution the seam column has phi = 0 and 2 pi at once: compare modulo the period.
    if (map.vertex_u_period.size() && map.vertex_u_period[v] > 0.0)
      got.x() += map.vertex_u_period[v] * std::round((s.uv(v, 0) - got.x()) / map.vertex_u_period[v]);
    worst = worst.cwiseMax((got - s.uv.row(v).transpose()).cwiseAbs());
  }
  return worst;
}

TEST_P(AnalyticUvMap, VertexUvMatchesArcLengthCoordinates) {
  const AnalyticSurface s = GetParam().make();
  const MeshIndex mesh(s.vertices, s.faces);
  const UvMap map = build_uv_map(mesh, s.type, s.frame);
  const Eigen::Vector2d error = max_uv_error(map, s);
  std::cout << "  " << s.name << ": max |u error| " << 1e3 * error.x() << " mm, max |v error| " << 1e3 * error.y()
            << " mm\n";
  EXPECT_LT(error.maxCoeff(), 0.5e-3) << s.name;
  for (const auto& w : map.warnings) ADD_FAILURE() << s.name << ": unexpected warning: " << w;
  ASSERT_FALSE(map.c0.points.empty());
  // v = 0 at the end of C_0 nearer the S_f origin.
  const Eigen::Vector3d origin = s.frame.translation();
  EXPECT_LE((map.c0.points.front() - origin).norm(), (map.c0.points.back() - origin).norm() + 1e-12);
}

TEST_P(AnalyticUvMap, InvariantUnderRigidMotion) {
  const AnalyticSurface s = GetParam().make();
  Eigen::Isometry3d motion = Eigen::Isometry3d::Identity();
  motion.rotate(Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized()));
  motion.translation() << 0.3, -1.2, 2.5;
  const AnalyticSurface t = testing::moved(s, motion);
  const UvMap a = build_uv_map(MeshIndex(s.vertices, s.faces), s.type, s.frame);
  const UvMap b = build_uv_map(MeshIndex(t.vertices, t.faces), t.type, t.frame);
  EXPECT_LT((a.vertex_uv - b.vertex_uv).cwiseAbs().maxCoeff(), 1e-9);
  ASSERT_EQ(a.c0.points.size(), b.c0.points.size());
  EXPECT_LT((motion * a.c0.points.front() - b.c0.points.front()).norm(), 1e-9);
  EXPECT_NEAR(a.c0.length(), b.c0.length(), 1e-9);
}

INSTANTIATE_TEST_SUITE_P(Surfaces, AnalyticUvMap,
                         ::testing::Values(Case{"sine", make_sine}, Case{"cylinder", make_cylinder},
                                           Case{"full_cylinder", make_full_cylinder}, Case{"cone", make_cone},
                                           Case{"bell", make_bell}, Case{"l_wall", make_l_wall}),
                         [](const auto& info) { return std::string(info.param.name); });

/// Mesh files keep float32 (STL) or a few decimals: vertices placed on the oblique edge phi = 150 deg
/// of a sector come back just beside that half-plane. The map must not take them for section starts.
TEST(UvMap, SectorEdgeSurvivesFloat32Coordinates) {
  for (AnalyticSurface s : {testing::cylinder(5 * testing::kPi / 6), testing::bell(5 * testing::kPi / 6)}) {
    s.vertices = s.vertices.cast<float>().cast<double>();
    const UvMap map = build_uv_map(MeshIndex(s.vertices, s.faces), s.type, s.frame);
    EXPECT_LT(max_uv_error(map, s).maxCoeff(), 0.5e-3) << s.name;
    for (const auto& w : map.warnings) ADD_FAILURE() << s.name << ": unexpected warning: " << w;
  }
}

TEST(CurveC0, FollowsTheFrameAndHasTheSectionLength) {
  const AnalyticSurface s = testing::cylinder();
  const MeshIndex mesh(s.vertices, s.faces);
  const Curve c0 = curve_c0(mesh, SurfaceType::SoR, s.frame);
  EXPECT_NEAR(c0.length(), 0.4, 1e-9);  // the meridian at phi = 0 of a 0.4 m tall cylinder
  EXPECT_NEAR(c0.points.front().z(), 0.0, 1e-12);
  Eigen::Isometry3d turned = Eigen::Isometry3d::Identity();
  turned.rotate(Eigen::AngleAxisd(testing::kPi / 2, Eigen::Vector3d::UnitZ()));
  const Curve c90 = curve_c0(mesh, SurfaceType::SoR, turned);
  ASSERT_FALSE(c90.points.empty());
  EXPECT_NEAR(c90.points.front().y(), 0.2, 1e-9);  // now the meridian at phi = 90 deg
  EXPECT_NEAR(c90.points.front().x(), 0.0, 1e-9);
}

TEST(Diagnostics, SectionThatMissesThePartThrows) {
  const AnalyticSurface s = testing::extruded_sine();
  Eigen::Isometry3d above = Eigen::Isometry3d::Identity();
  above.translation() << 0, 0, 2.0;  // the xy-plane of S_f passes above the wall
  try {
    build_uv_map(MeshIndex(s.vertices, s.faces), SurfaceType::SoT, above);
    FAIL() << "expected InvalidInputError";
  } catch (const InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("misses the mesh"), std::string::npos) << e.what();
  }
  const MeshIndex mesh(s.vertices, s.faces);
  EXPECT_TRUE(curve_c0(mesh, SurfaceType::SoT, above).points.empty());
}

TEST(Diagnostics, SoTAlongTheWrongAxisIsReported) {
  const AnalyticSurface s = testing::extruded_sine();
  Eigen::Isometry3d sideways = Eigen::Isometry3d::Identity();  // S_f z along the wall's x instead of its z
  sideways.rotate(Eigen::AngleAxisd(testing::kPi / 2, Eigen::Vector3d::UnitY()));
  sideways.translation() << 0.05, 0, 0;
  bool reported = false;
  try {
    const UvMap map = build_uv_map(MeshIndex(s.vertices, s.faces), SurfaceType::SoT, sideways);
    reported = !map.warnings.empty();
  } catch (const InvalidInputError&) {
    reported = true;
  }
  EXPECT_TRUE(reported);
}

TEST(Diagnostics, SoRWithTheAxisOffThePartIsReported) {
  const AnalyticSurface s = testing::cone(2 * testing::kPi, 48, 20);
  Eigen::Isometry3d off = Eigen::Isometry3d::Identity();
  off.translation() << 0.15, 0.05, 0;  // the axis inside the cone's wall region, far from its true axis
  bool reported = false;
  try {
    const UvMap map = build_uv_map(MeshIndex(s.vertices, s.faces), SurfaceType::SoR, off);
    reported = !map.warnings.empty();
    for (const auto& w : map.warnings) std::cout << "  warning: " << w << "\n";
  } catch (const InvalidInputError& e) {
    std::cout << "  error: " << e.what() << "\n";
    reported = true;
  }
  EXPECT_TRUE(reported);
}

TEST(SurfaceType, ParsesNamesAndRejectsOthers) {
  EXPECT_EQ(surface_type_from_string("SoTR"), SurfaceType::SoTR);
  EXPECT_STREQ(to_string(SurfaceType::SoR), "SoR");
  EXPECT_THROW(surface_type_from_string("sor"), InvalidInputError);
}

}  // namespace
}  // namespace freecover
