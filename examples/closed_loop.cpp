// hlmpc-closed-loop: a receding-horizon lane change towards a gap moving at 2 m/s, solved by the
// structured MPC every 0.1 s (warm-started from the shifted solution); the first instance is also
// solved by NLopt SLSQP for comparison. Prints one line per second and a summary.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "demo_arguments.hpp"
#include "hlmpc/mpc/decision_layout.hpp"
#include "hlmpc/mpc/problem.hpp"
#include "hlmpc/solvers/nlopt_solver.hpp"
// The structured solver for the dynamic bicycle, precompiled in the programs library; a program
// of your own includes "hlmpc/solvers/structured_solver.hpp" instead and compiles it itself.
#include "programs/solvers.hpp"

int main(int argc, char** argv) {
  if (const int rc = programs::demo_arguments(
          argc, argv,
          "A receding-horizon lane change towards a moving gap, solved by the structured MPC every "
          "0.1 s; the first instance also by NLopt SLSQP.",
          "hlmpc-closed-loop");
      rc >= 0) {
    return rc;
  }
  using Car = hlmpc::DynamicBicycle;
  const hlmpc::MpcProblem<Car> problem;
  hlmpc::StructuredSolver<Car> solver(problem);
  hlmpc::MpcInstance<Car> in;
  in.x0 << 30, -2.5, 0, 5, 0, 0;
  const double gap_speed = 2.0;
  in.x_goal << 50, 2.5, 0, gap_speed, 0, 0;
  Eigen::VectorXd z(13);  // a moderate decision vector: prepare in lane, then merge
  z << 45, -1.0, 0.1, 6, 0, 0, 1, 1, 1, 1, 1, 1, 2;
  in.tracking = hlmpc::AugmentedLayout::tracking<Car>(z, problem.settings());

  hlmpc::NloptSolver<Car> slsqp(problem);
  const auto reference = slsqp.solve(in);
  const auto* r = &solver.solve(in);
  std::printf("first instance: structured %s, %d iterations, cost %.6f, %.2f ms\n",
              std::string(hlmpc::to_string(r->status)).c_str(), r->iterations, r->cost,
              r->solve_time * 1e3);
  std::printf("                slsqp      %s, %d evaluations, cost %.6f, %.2f ms\n",
              std::string(hlmpc::to_string(reference.status)).c_str(), reference.iterations,
              reference.cost, reference.solve_time * 1e3);

  std::vector<double> times;
  int converged = 0;
  std::printf("%6s %8s %8s %8s %8s %6s %9s\n", "t [s]", "p_x", "p_y", "phi", "v_x", "iter",
              "solve ms");
  for (int step = 0; step < 100; ++step) {
    if (!r->usable()) {
      std::printf("solver result not usable at t = %.1f: %s\n", in.t, r->message.c_str());
      return 1;
    }
    in.u_prev = r->u.col(0);
    in.x0 = problem.model().step(hlmpc::State<Car>(in.x0), hlmpc::Input<Car>(r->u.col(0)), 0.1);
    in.t += 0.1;
    in.x_goal(0) += 0.1 * gap_speed;
    r = &solver.solve(in, hlmpc::WarmStart::shifted);
    times.push_back(r->solve_time * 1e3);
    converged += r->status == hlmpc::Status::converged;
    if ((step + 1) % 10 == 0) {
      std::printf("%6.1f %8.2f %8.2f %8.3f %8.2f %6d %9.3f\n", in.t, in.x0(0), in.x0(1), in.x0(2),
                  in.x0(3), r->iterations, r->solve_time * 1e3);
    }
  }
  std::sort(times.begin(), times.end());
  std::printf("closed loop: %d/100 converged, solve time median %.3f ms, max %.3f ms\n", converged,
              times[times.size() / 2], times.back());
  std::printf("final lateral position %.3f m (gap lane centre 2.5 m)\n", in.x0(1));
  // The check CTest runs: nearly every solve converged and the car ended in the gap lane.
  return converged >= 95 && std::abs(in.x0(1) - 2.5) < 0.05 ? 0 : 1;
}
