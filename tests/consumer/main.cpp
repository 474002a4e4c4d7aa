// Links the installed freecover and checks one known number: the Panda flange at q = 0.
#include <freecover/robot/robot_model.hpp>

#include <cmath>
#include <cstdio>

int main() {
  const auto robot = freecover::RobotModel::builtin("panda");
  const Eigen::Vector3d p = robot.fk(Eigen::VectorXd::Zero(robot.dof())).translation();
  std::printf("freecover consumer: panda flange at q=0: %.4f %.4f %.4f\n", p.x(), p.y(), p.z());
  const bool ok = std::abs(p.x() - 0.088) < 1e-9 && std::abs(p.y()) < 1e-9 && std::abs(p.z() - 0.926) < 1e-9;
  return ok ? 0 : 1;
}
