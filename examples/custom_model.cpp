// A vehicle model written in user code, with no change to hlmpc: a unicycle with acceleration and
// yaw-rate inputs. It satisfies hlmpc::VehicleModel, so the MPC and both solvers take it as is.
#include <cmath>
#include <cstdio>
#include <string>

#include "demo_arguments.hpp"
#include "hlmpc/hlmpc.hpp"
#include "hlmpc/testing/check_model.hpp"

/// State [p_x, p_y, phi, v], input [a, yaw rate].
struct Unicycle {
  static constexpr int nx = 4;
  static constexpr int nu = 2;
  static constexpr int lateral_position_index = 1;

  template <class T>
  Eigen::Matrix<T, 4, 1> step(const Eigen::Matrix<T, 4, 1>& x, const Eigen::Matrix<T, 2, 1>& u,
                              double dt) const {
    using std::cos;
    using std::sin;
    Eigen::Matrix<T, 4, 1> next;
    next << x(0) + dt * x(3) * cos(x(2)), x(1) + dt * x(3) * sin(x(2)), x(2) + dt * u(1),
        x(3) + dt * u(0);
    return next;
  }

  void jacobians(const Eigen::Vector4d& x, const Eigen::Vector2d&, double dt, Eigen::Matrix4d& a,
                 Eigen::Matrix<double, 4, 2>& b) const {
    a.setIdentity();
    a(0, 2) = -dt * x(3) * std::sin(x(2));
    a(0, 3) = dt * std::cos(x(2));
    a(1, 2) = dt * x(3) * std::cos(x(2));
    a(1, 3) = dt * std::sin(x(2));
    b.setZero();
    b(2, 1) = dt;
    b(3, 0) = dt;
  }
};

static_assert(hlmpc::VehicleModel<Unicycle>);

int main(int argc, char** argv) {
  if (const int rc = programs::demo_arguments(
          argc, argv,
          "A vehicle model written in user code (a unicycle), checked and used by the MPC as is.",
          "hlmpc-custom-model");
      rc >= 0) {
    return rc;
  }
  const Unicycle model;
  // The same checks the library runs on its own models.
  const Eigen::Vector4d x_check(1, 2, 0.3, 5);
  const Eigen::Vector2d u_check(0.5, 0.1);
  std::printf("Jacobian check: vs central differences %.1e, vs autodiff %.1e\n",
              hlmpc::testing::jacobian_error_vs_central_differences(model, x_check, u_check, 0.1),
              hlmpc::testing::jacobian_error_vs_autodiff(model, x_check, u_check, 0.1));

  hlmpc::MpcSettings<Unicycle> settings;
  settings.state_weight << 10, 10, 10, 1;
  const hlmpc::MpcProblem<Unicycle> problem(model, settings);
  hlmpc::MpcInstance<Unicycle> in;
  in.x0 << 0, -2.5, 0, 5;
  in.x_goal << 30, 2.5, 0, 5;

  hlmpc::StructuredSolver<Unicycle> structured(problem);
  hlmpc::NloptSolver<Unicycle> slsqp(problem);
  const auto a = structured.solve(in);
  const auto b = slsqp.solve(in);
  std::printf("structured: %s, %d iterations, cost %.6f, %.2f ms\n",
              std::string(hlmpc::to_string(a.status)).c_str(), a.iterations, a.cost,
              a.solve_time * 1e3);
  std::printf("slsqp:      %s, %d evaluations, cost %.6f, %.2f ms\n",
              std::string(hlmpc::to_string(b.status)).c_str(), b.iterations, b.cost,
              b.solve_time * 1e3);
  std::printf("relative cost difference %.2e\n", (b.cost - a.cost) / a.cost);
  // Both solvers must agree on this instance (the check CTest runs).
  return a.usable() && b.usable() && std::abs(b.cost - a.cost) / a.cost < 1e-4 ? 0 : 1;
}
