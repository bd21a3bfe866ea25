// A separate test program: it replaces the global operator new to count heap allocations, and
// checks that a warm structured solve allocates nothing.
#include <doctest/doctest.h>

#include <atomic>
#include <cstdlib>
#include <new>
#include <vector>

#include "../mpc_fixtures.hpp"

namespace {
std::atomic<long> allocations{0};
// Escapes the sanity check's allocations, which the compiler may otherwise elide.
std::vector<int>* volatile escaped = nullptr;
}  // namespace

void* operator new(std::size_t size) {
  allocations.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t) noexcept {
  std::free(p);
}

TEST_CASE("the allocation counter sees allocations") {
  const long before = allocations.load();
  escaped = new std::vector<int>(10);
  const long after = allocations.load();
  delete escaped;
  CHECK(after - before >= 2);
}

TEST_CASE_TEMPLATE("a warm solve() of the real-time solvers does not allocate", S,
                   hlmpc::StructuredSolver<hlmpc_test::Car>,
                   hlmpc::ActiveSetSolver<hlmpc_test::Car>) {
  using hlmpc_test::Car;
  const hlmpc::MpcProblem<Car> problem;
  S solver(problem);
  std::mt19937_64 rng(3);
  auto in = hlmpc_test::random_instance(rng, problem.settings());
  const auto* r = &solver.solve(in);  // cold start, may allocate nothing either
  int checked = 0;
  for (int step = 0; step < 30; ++step) {
    in.u_prev = r->u.col(0);
    in.x0 = problem.model().step(hlmpc::State<Car>(in.x0), hlmpc::Input<Car>(r->u.col(0)), 0.1);
    in.t += 0.1;
    const long before = allocations.load();
    r = &solver.solve(in, hlmpc::WarmStart::shifted);
    const long after = allocations.load();
    if (r->status == hlmpc::Status::converged) {
      CHECK(after - before == 0);
      ++checked;
    }
  }
  CHECK(checked >= 20);
}

TEST_CASE_TEMPLATE("a warm rate-limited solve() of the real-time solvers does not allocate", S,
                   hlmpc::StructuredSolver<hlmpc_test::Car>,
                   hlmpc::ActiveSetSolver<hlmpc_test::Car>) {
  using hlmpc_test::Car;
  hlmpc::MpcSettings<Car> settings;
  settings.input_rate_lower << -5.0, -0.5;
  settings.input_rate_upper << 5.0, 0.5;
  const hlmpc::MpcProblem<Car> problem(Car{}, settings);
  S solver(problem);
  std::mt19937_64 rng(5);
  auto in = hlmpc_test::random_instance(rng, problem.settings());
  in.u_prev << 1.0, 0.3;
  const auto* r = &solver.solve(in);
  int checked = 0;
  for (int step = 0; step < 30; ++step) {
    in.u_prev = r->u.col(0);
    in.x0 = problem.model().step(hlmpc::State<Car>(in.x0), hlmpc::Input<Car>(r->u.col(0)), 0.1);
    in.t += 0.1;
    const long before = allocations.load();
    r = &solver.solve(in, hlmpc::WarmStart::shifted);
    const long after = allocations.load();
    if (r->status == hlmpc::Status::converged) {
      CHECK(after - before == 0);
      ++checked;
    }
  }
  CHECK(checked >= 20);
}
