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

// Drives `solver` through 30 warm closed-loop solves from `in` and checks that none of those that
// converge allocates.
template <class S>
void check_warm_solves_do_not_allocate(S& solver, hlmpc::MpcInstance<hlmpc_test::Car> in) {
  using hlmpc_test::Car;
  const auto& problem = solver.problem();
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

TEST_CASE_TEMPLATE("a warm solve() of the real-time solvers does not allocate", S,
                   hlmpc::StructuredSolver<hlmpc_test::Car>,
                   hlmpc::ActiveSetSolver<hlmpc_test::Car>) {
  const hlmpc::MpcProblem<hlmpc_test::Car> problem;
  S solver(problem);
  std::mt19937_64 rng(3);
  check_warm_solves_do_not_allocate(solver, hlmpc_test::random_instance(rng, problem.settings()));
}

TEST_CASE_TEMPLATE("a warm rate-limited solve() of the real-time solvers does not allocate", S,
                   hlmpc::StructuredSolver<hlmpc_test::Car>,
                   hlmpc::ActiveSetSolver<hlmpc_test::Car>) {
  using hlmpc_test::Car;
  const hlmpc::MpcProblem<Car> problem(
      Car{}, hlmpc::with_actuation(hlmpc::MpcSettings<Car>{}, hlmpc::Actuation::rate_limited));
  S solver(problem);
  std::mt19937_64 rng(5);
  auto in = hlmpc_test::random_instance(rng, problem.settings());
  in.u_prev << 1.0, 0.3;
  check_warm_solves_do_not_allocate(solver, in);
}
