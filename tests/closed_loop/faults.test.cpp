// Fault injection in the closed-loop controller: NaN from the model, an exception from a
// user-written model, an off-road (infeasible) initial state, an iteration cap of 1, a zero
// deadline. Each step's status is recorded and the applied input is finite and in bounds.
#include <doctest/doctest.h>

#include <memory>
#include <stdexcept>

#include "hlmpc/hlmpc.hpp"
#include "programs/solvers.hpp"  // the programs library's solvers, compiled once

namespace {

using Car = hlmpc::DynamicBicycle;

struct Fault {
  enum class Mode { none, nan, exception } mode = Mode::none;
};

// A user-written model wrapping the dynamic bicycle, with a switchable fault.
struct FaultyBicycle {
  static constexpr int nx = 6, nu = 2, lateral_position_index = 1;
  Car base = Car();
  std::shared_ptr<Fault> fault = std::make_shared<Fault>();
  hlmpc::State<FaultyBicycle> step(const hlmpc::State<FaultyBicycle>& x,
                                   const hlmpc::Input<FaultyBicycle>& u, double dt) const {
    check();
    return base.step(x, u, dt);
  }
  void jacobians(const hlmpc::State<FaultyBicycle>& x, const hlmpc::Input<FaultyBicycle>& u,
                 double dt, hlmpc::StateJacobian<FaultyBicycle>& a,
                 hlmpc::InputJacobian<FaultyBicycle>& b) const {
    check();
    base.jacobians(x, u, dt, a, b);
    if (fault->mode == Fault::Mode::nan) a(0, 0) = NAN;
  }
  static hlmpc::State<FaultyBicycle> default_state_weight() { return Car::default_state_weight(); }

 private:
  void check() const {
    if (fault->mode == Fault::Mode::exception) throw std::runtime_error("user model fault");
  }
};
static_assert(hlmpc::VehicleModel<FaultyBicycle>);

// NaN in the step itself, not only in the Jacobians.
struct NanStepBicycle : FaultyBicycle {
  hlmpc::State<FaultyBicycle> step(const hlmpc::State<FaultyBicycle>& x,
                                   const hlmpc::Input<FaultyBicycle>& u, double dt) const {
    auto next = FaultyBicycle::step(x, u, dt);
    if (fault->mode == Fault::Mode::nan) next(4) = NAN;
    return next;
  }
};

template <class M>
void check_safe(const hlmpc::ControlStep<M>& step, const hlmpc::MpcSettings<M>& s) {
  REQUIRE(step.u.allFinite());
  CHECK((step.u.array() >= s.input_lower.array()).all());
  CHECK((step.u.array() <= s.input_upper.array()).all());
}

// Drives a healthy plant with a controller whose model faults during steps [from, to).
template <class M>
std::vector<hlmpc::ControlStep<M>> drive(M model, int from, int to, Fault::Mode mode) {
  const hlmpc::MpcProblem<M> problem(model);
  hlmpc::StructuredSolver<M> solver(problem);
  hlmpc::MpcController<hlmpc::StructuredSolver<M>> controller(solver);
  controller.reset();
  const Car plant;
  hlmpc::MpcInstance<M> in;
  in.x0 << 0, -2.5, 0, 6, 0, 0;
  in.x_goal << 40, 2.5, 0, 4, 0, 0;
  std::vector<hlmpc::ControlStep<M>> steps;
  for (int k = 0; k < 30; ++k) {
    model.fault->mode = k >= from && k < to ? mode : Fault::Mode::none;
    steps.push_back(controller.control(in));
    check_safe(steps.back(), problem.settings());
    in.u_prev = steps.back().u;
    in.x0 = plant.step(in.x0, steps.back().u, 0.1);
    in.t += 0.1;
    in.x_goal(0) += 0.4;
    REQUIRE(in.x0.allFinite());
  }
  return steps;
}

}  // namespace

TEST_CASE("fault: NaN Jacobians from the model") {
  const auto steps = drive(FaultyBicycle(), 5, 10, Fault::Mode::nan);
  for (int k = 5; k < 10; ++k) {
    CAPTURE(k);
    CHECK(steps[k].status == hlmpc::Status::failed);
    CHECK(steps[k].source == hlmpc::InputSource::shifted_plan);
    CHECK_FALSE(steps[k].message.empty());
  }
  CHECK(steps[10].source == hlmpc::InputSource::mpc);
}

TEST_CASE("fault: NaN states from the model's step") {
  const auto steps = drive(NanStepBicycle(), 5, 10, Fault::Mode::nan);
  for (int k = 5; k < 10; ++k) {
    CAPTURE(k);
    CHECK(steps[k].status == hlmpc::Status::failed);
    CHECK(steps[k].source != hlmpc::InputSource::mpc);
  }
  CHECK(steps[12].source == hlmpc::InputSource::mpc);
}

TEST_CASE("fault: an exception from a user-written model") {
  const auto steps = drive(FaultyBicycle(), 0, 3, Fault::Mode::exception);
  for (int k = 0; k < 3; ++k) {
    CAPTURE(k);
    CHECK(steps[k].status == hlmpc::Status::failed);
    CHECK(steps[k].source == hlmpc::InputSource::brake);  // no plan yet: brake
    CHECK(steps[k].message.find("user model fault") != std::string::npos);
  }
  CHECK(steps[3].source == hlmpc::InputSource::mpc);
}

TEST_CASE("fault: an off-road initial state stays solvable and reports the violation") {
  const hlmpc::MpcProblem<Car> problem;
  hlmpc::StructuredSolver<Car> solver(problem);
  hlmpc::MpcController<hlmpc::StructuredSolver<Car>> controller(solver);
  hlmpc::MpcInstance<Car> in;
  in.x0 << 0, -7.5, 0.3, 5, 0, 0;  // 3.5 m outside the road bound
  in.x_goal << 40, 2.5, 0, 4, 0, 0;
  const auto step = controller.control(in);
  check_safe(step, problem.settings());
  CHECK(step.source == hlmpc::InputSource::mpc);
  CHECK(solver.result().constraint_violation > 0);
  CHECK(step.status != hlmpc::Status::failed);
}

TEST_CASE("fault: an iteration cap of 1 and a zero deadline give usable, recorded stops") {
  for (bool deadline : {false, true}) {
    CAPTURE(deadline);
    const hlmpc::MpcProblem<Car> problem;
    hlmpc::StructuredSolverSettings s;
    if (deadline) {
      s.deadline = 0.0;
    } else {
      s.max_iterations = 1;
    }
    hlmpc::StructuredSolver<Car> solver(problem, s);
    hlmpc::MpcController<hlmpc::StructuredSolver<Car>> controller(solver);
    hlmpc::MpcInstance<Car> in;
    in.x0 << 0, -2.5, 0, 6, 0, 0;
    in.x_goal << 40, 2.5, 0, 4, 0, 0;
    for (int k = 0; k < 10; ++k) {
      const auto step = controller.control(in);
      check_safe(step, problem.settings());
      CHECK(step.status == (deadline ? hlmpc::Status::deadline : hlmpc::Status::max_iterations));
      in.u_prev = step.u;
      in.x0 = problem.model().step(in.x0, step.u, 0.1);
      REQUIRE(in.x0.allFinite());
    }
  }
}
