/// @file
/// IPOPT back end (optional; needs coinor-libipopt-dev and the `hlmpc_ipopt` CMake target):
/// multiple shooting with sparse derivatives, as the paper solved the MPC (CasADi + IPOPT).
#pragma once

#include <IpIpoptApplication.hpp>
#include <IpIpoptCalculatedQuantities.hpp>
#include <IpSolveStatistics.hpp>
#include <IpTNLP.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <exception>
#include <limits>
#include <string>
#include <vector>

#include "hlmpc/core/exceptions.hpp"
#include "hlmpc/core/numerical_diff.hpp"
#include "hlmpc/mpc/problem.hpp"
#include "hlmpc/mpc/solve_result.hpp"

namespace hlmpc {

/// Settings of the IPOPT solver.
struct IpoptSolverSettings {
  int max_iterations = 3000;                                  ///< IPOPT max_iter
  double tolerance = 1e-8;                                    ///< IPOPT tol (its scaled NLP error)
  double deadline = std::numeric_limits<double>::infinity();  ///< IPOPT max_cpu_time [s]
  bool exact_hessian = true;  ///< exact Lagrangian Hessian (else IPOPT's limited-memory BFGS)

  /// Throws hlmpc::invalid_argument naming the first bad field.
  void validate() const { detail::require_stopping_criteria(max_iterations, tolerance, deadline); }
};

namespace detail {

// The multiple-shooting NLP for IPOPT. Variables: [u_0, x_1, u_1, x_2, ..., u_{N-1}, x_N] then the
// road slacks s_1..s_N. Constraints: x_{k+1} - f(x_k, u_k) = 0, p_y,k - s_k <= max, p_y,k + s_k
// >= min, and for each rate-limited input i, dt rate_lower <= u_k,i - u_{k-1},i <= dt rate_upper
// (linear). The Lagrangian Hessian's dynamics part comes from forward differences of the model's
// analytic Jacobians.
template <VehicleModel M>
class IpoptNlp : public Ipopt::TNLP {
 public:
  using Index = Ipopt::Index;
  using Number = Ipopt::Number;
  static constexpr int nx = M::nx, nu = M::nu, block = nx + nu;

  IpoptNlp(const MpcProblem<M>& problem, const MpcInstance<M>& in, const InputTrajectory<M>& u0)
      : problem_(problem), in_(in), n_(problem.horizon()), start_(u0) {
    const auto& s = problem.settings();
    for (int i = 0; i < nu; ++i) {
      if (std::isfinite(s.input_rate_lower(i)) || std::isfinite(s.input_rate_upper(i))) {
        rate_limited_.push_back(i);
      }
    }
  }

  int u_index(int k) const { return k * block; }
  int x_index(int k) const { return (k - 1) * block + nu; }  // k = 1..N
  int s_index(int k) const { return n_ * block + (k - 1); }
  int num_vars() const { return n_ * block + n_; }

  bool get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_h,
                    IndexStyleEnum& style) override {
    n = num_vars();
    const int rated = static_cast<int>(rate_limited_.size());
    m = n_ * nx + 2 * n_ + n_ * rated;
    nnz_jac = n_ * (nx + nx * nu) + (n_ - 1) * nx * nx + 4 * n_ + (2 * n_ - 1) * rated;
    nnz_h = nu * (nu + 1) / 2 + (n_ - 1) * block * (block + 1) / 2 + nx + (n_ - 1) * nu;
    style = C_STYLE;
    return true;
  }

  bool get_bounds_info(Index n, Number* xl, Number* xu, Index m, Number* gl, Number* gu) override {
    const auto& s = problem_.settings();
    for (Index i = 0; i < n; ++i) {
      xl[i] = -2e19;
      xu[i] = 2e19;
    }
    for (int k = 0; k < n_; ++k) {
      for (int i = 0; i < nu; ++i) {
        xl[u_index(k) + i] = s.input_lower(i);
        xu[u_index(k) + i] = s.input_upper(i);
      }
    }
    for (int k = 1; k <= n_; ++k) xl[s_index(k)] = 0.0;
    for (Index j = 0; j < n_ * nx; ++j) gl[j] = gu[j] = 0.0;
    for (int k = 1; k <= n_; ++k) {
      const Index r = n_ * nx + 2 * (k - 1);
      gl[r] = -2e19;
      gu[r] = s.lateral_max;
      gl[r + 1] = s.lateral_min;
      gu[r + 1] = 2e19;
    }
    for (int k = 0; k < n_; ++k) {
      for (std::size_t q = 0; q < rate_limited_.size(); ++q) {
        const int i = rate_limited_[q];
        const Index r = rate_row(k, q);
        gl[r] = std::isfinite(s.input_rate_lower(i)) ? s.dt * s.input_rate_lower(i) : -2e19;
        gu[r] = std::isfinite(s.input_rate_upper(i)) ? s.dt * s.input_rate_upper(i) : 2e19;
      }
    }
    (void)m;
    return true;
  }

  bool get_starting_point(Index, bool init_x, Number* w, bool, Number*, Number*, Index, bool,
                          Number*) override {
    if (!init_x) return true;
    StateTrajectory<M> x(nx, n_ + 1);
    problem_.rollout(in_.x0, start_, x);
    for (int k = 0; k < n_; ++k) {
      for (int i = 0; i < nu; ++i) w[u_index(k) + i] = start_(i, k);
      for (int i = 0; i < nx; ++i) w[x_index(k + 1) + i] = x(i, k + 1);
      w[s_index(k + 1)] = problem_.road_violation(x(M::lateral_position_index, k + 1)) + 1e-3;
    }
    return true;
  }

  State<M> state(const Number* w, int k) const {
    return k == 0 ? in_.x0 : State<M>(Eigen::Map<const State<M>>(w + x_index(k)));
  }
  Input<M> input(const Number* w, int k) const {
    return Eigen::Map<const Input<M>>(w + u_index(k));
  }

  bool eval_f(Index, const Number* w, bool, Number& f) override {
    double j = 0;
    for (int k = 0; k <= n_; ++k) {
      j += problem_.state_cost(in_, k, state(w, k));
      if (k < n_) j += problem_.input_cost(input(w, k), k == 0 ? in_.u_prev : input(w, k - 1));
      if (k >= 1) j += problem_.settings().road_penalty * w[s_index(k)];
    }
    f = j;
    return std::isfinite(j);
  }

  bool eval_grad_f(Index n, const Number* w, bool, Number* g) override {
    const auto& s = problem_.settings();
    std::fill(g, g + n, 0.0);
    for (int k = 1; k <= n_; ++k) {
      const State<M> x = state(w, k);
      const State<M> gx =
          2.0 * s.state_weight.cwiseProduct(x - in_.goal_at(k, s.dt)) +
          2.0 * problem_.tracking_weight(in_, k).cwiseProduct(x - in_.tracking.reference);
      for (int i = 0; i < nx; ++i) g[x_index(k) + i] = gx(i);
      g[s_index(k)] = s.road_penalty;
    }
    for (int k = 0; k < n_; ++k) {
      const Input<M> u = input(w, k);
      const Input<M> before = k == 0 ? in_.u_prev : input(w, k - 1);
      Input<M> gu =
          2.0 * s.input_weight.cwiseProduct(u) + 2.0 * s.input_rate_weight.cwiseProduct(u - before);
      if (k + 1 < n_) gu -= 2.0 * s.input_rate_weight.cwiseProduct(input(w, k + 1) - u);
      for (int i = 0; i < nu; ++i) g[u_index(k) + i] = gu(i);
    }
    return true;
  }

  bool eval_g(Index, const Number* w, bool, Index, Number* g) override {
    for (int k = 0; k < n_; ++k) {
      const State<M> next = problem_.model().step(state(w, k), input(w, k), problem_.settings().dt);
      const State<M> defect = state(w, k + 1) - next;
      for (int i = 0; i < nx; ++i) g[k * nx + i] = defect(i);
    }
    for (int k = 1; k <= n_; ++k) {
      const double py = w[x_index(k) + M::lateral_position_index];
      const Index r = n_ * nx + 2 * (k - 1);
      g[r] = py - w[s_index(k)];
      g[r + 1] = py + w[s_index(k)];
    }
    for (int k = 0; k < n_; ++k) {
      const Input<M> before = k == 0 ? in_.u_prev : input(w, k - 1);
      const Input<M> change = input(w, k) - before;
      for (std::size_t q = 0; q < rate_limited_.size(); ++q) {
        g[rate_row(k, q)] = change(rate_limited_[q]);
      }
    }
    return true;
  }

  bool eval_jac_g(Index, const Number* w, bool, Index, Index, Index* rows, Index* cols,
                  Number* values) override {
    Index e = 0;
    StateJacobian<M> a;
    InputJacobian<M> b;
    for (int k = 0; k < n_; ++k) {
      if (values)
        problem_.model().jacobians(state(w, k), input(w, k), problem_.settings().dt, a, b);
      for (int i = 0; i < nx; ++i) {
        if (values) {
          values[e] = 1.0;
        } else {
          rows[e] = k * nx + i;
          cols[e] = x_index(k + 1) + i;
        }
        ++e;
        for (int j = 0; j < nu; ++j, ++e) {
          if (values) {
            values[e] = -b(i, j);
          } else {
            rows[e] = k * nx + i;
            cols[e] = u_index(k) + j;
          }
        }
        if (k >= 1) {
          for (int j = 0; j < nx; ++j, ++e) {
            if (values) {
              values[e] = -a(i, j);
            } else {
              rows[e] = k * nx + i;
              cols[e] = x_index(k) + j;
            }
          }
        }
      }
    }
    for (int k = 1; k <= n_; ++k) {
      const Index r = n_ * nx + 2 * (k - 1);
      const Index py = x_index(k) + M::lateral_position_index, sk = s_index(k);
      const Index rr[4] = {r, r, r + 1, r + 1}, cc[4] = {py, sk, py, sk};
      const double vv[4] = {1.0, -1.0, 1.0, 1.0};
      for (int q = 0; q < 4; ++q, ++e) {
        if (values) {
          values[e] = vv[q];
        } else {
          rows[e] = rr[q];
          cols[e] = cc[q];
        }
      }
    }
    for (int k = 0; k < n_; ++k) {
      for (std::size_t q = 0; q < rate_limited_.size(); ++q) {
        const int i = rate_limited_[q];
        const Index r = rate_row(k, q);
        if (values) {
          values[e] = 1.0;
        } else {
          rows[e] = r;
          cols[e] = u_index(k) + i;
        }
        ++e;
        if (k >= 1) {
          if (values) {
            values[e] = -1.0;
          } else {
            rows[e] = r;
            cols[e] = u_index(k - 1) + i;
          }
          ++e;
        }
      }
    }
    return true;
  }

  bool eval_h(Index, const Number* w, bool, Number obj_factor, Index, const Number* lambda, bool,
              Index, Index* rows, Index* cols, Number* values) override {
    const auto& s = problem_.settings();
    Index e = 0;
    Eigen::Matrix<double, block, block> h;
    for (int k = 0; k < n_; ++k) {
      // Variables of this block: x_k (k >= 1) then u_k.
      const int first = k == 0 ? nx : 0;
      if (values) {
        h.setZero();
        if (k >= 1) {
          h.template topLeftCorner<nx, nx>().diagonal() =
              obj_factor * 2.0 * (s.state_weight + problem_.tracking_weight(in_, k));
        }
        Input<M> ru = 2.0 * (s.input_weight + s.input_rate_weight);
        if (k + 1 < n_) ru += 2.0 * s.input_rate_weight;
        h.template bottomRightCorner<nu, nu>().diagonal() = obj_factor * ru;
        h -= curvature(state(w, k), input(w, k), Eigen::Map<const State<M>>(lambda + k * nx));
      }
      for (int i = first; i < block; ++i) {
        for (int j = first; j <= i; ++j, ++e) {
          if (values) {
            values[e] = h(i, j);
          } else {
            rows[e] = var(k, i);
            cols[e] = var(k, j);
          }
        }
      }
    }
    for (int i = 0; i < nx; ++i, ++e) {
      if (values) {
        values[e] = obj_factor * 2.0 * s.state_weight(i);
      } else {
        rows[e] = cols[e] = x_index(n_) + i;
      }
    }
    for (int k = 1; k < n_; ++k) {
      for (int i = 0; i < nu; ++i, ++e) {
        if (values) {
          values[e] = -obj_factor * 2.0 * s.input_rate_weight(i);
        } else {
          rows[e] = u_index(k) + i;
          cols[e] = u_index(k - 1) + i;
        }
      }
    }
    return true;
  }

  void finalize_solution(Ipopt::SolverReturn status, Index, const Number* w, const Number*,
                         const Number*, Index, const Number*, const Number*, Number,
                         const Ipopt::IpoptData*, Ipopt::IpoptCalculatedQuantities* cq) override {
    status_ = status;
    solution_.resize(nu, n_);
    for (int k = 0; k < n_; ++k) solution_.col(k) = input(w, k);
    nlp_error_ = cq ? cq->curr_nlp_error() : NAN;  // the scaled error IPOPT compares with tol
  }

  Ipopt::SolverReturn status_ = Ipopt::INTERNAL_ERROR;
  InputTrajectory<M> solution_;
  double nlp_error_ = NAN;

 private:
  int var(int k, int i) const { return i < nx ? x_index(k) + i : u_index(k) + (i - nx); }
  // Row of the rate constraint of stage k on the q-th rate-limited input.
  Index rate_row(int k, std::size_t q) const {
    return n_ * nx + 2 * n_ + k * static_cast<int>(rate_limited_.size()) + static_cast<int>(q);
  }

  Eigen::Matrix<double, block, block> curvature(const State<M>& x, const Input<M>& u,
                                                const State<M>& lambda) const {
    StateJacobian<M> a;
    InputJacobian<M> b;
    problem_.model().jacobians(x, u, problem_.settings().dt, a, b);
    return weighted_dynamics_curvature(problem_.model(), x, u, problem_.settings().dt, lambda, a,
                                       b);
  }

  const MpcProblem<M>& problem_;
  const MpcInstance<M>& in_;
  int n_;
  InputTrajectory<M> start_;
  std::vector<int> rate_limited_;  // inputs with a finite rate bound
};

}  // namespace detail

/// The MPC solved by IPOPT (multiple shooting, exact sparse derivatives), the paper's solver: the
/// comparison anchor of the benchmarks and a cross-check in the tests.
///
/// @code
/// hlmpc::IpoptSolver<hlmpc::DynamicBicycle> ipopt(problem);
/// const auto& r = ipopt.solve(instance);
/// @endcode
template <VehicleModel M>
class IpoptSolver {
 public:
  using Model = M;                       ///< the vehicle model
  using Settings = IpoptSolverSettings;  ///< solver settings

  /// A solver for `problem`.
  explicit IpoptSolver(MpcProblem<M> problem, Settings settings = {})
      : problem_(std::move(problem)), settings_(settings), app_(IpoptApplicationFactory()) {
    settings_.validate();
    app_->Options()->SetIntegerValue("print_level", 0);
    app_->Options()->SetStringValue("sb", "yes");
    app_->Options()->SetIntegerValue("max_iter", settings_.max_iterations);
    app_->Options()->SetNumericValue("tol", settings_.tolerance);
    if (std::isfinite(settings_.deadline)) {
      // IPOPT 3.11 (Debian 12) limits CPU time; a single-threaded solve's CPU time is its wall
      // time.
      app_->Options()->SetNumericValue("max_cpu_time", std::max(1e-6, settings_.deadline));
    }
    if (!settings_.exact_hessian) {
      app_->Options()->SetStringValue("hessian_approximation", "limited-memory");
    }
    app_->Options()->SetStringValue("mu_strategy", "adaptive");
    if (app_->Initialize() != Ipopt::Solve_Succeeded) {
      throw invalid_argument("IPOPT could not be initialised");
    }
    result_.x.resize(M::nx, problem_.horizon() + 1);
    result_.u.resize(M::nu, problem_.horizon());
  }

  /// The problem.
  const MpcProblem<M>& problem() const { return problem_; }
  /// The result of the last solve.
  const SolveResult<M>& result() const { return result_; }
  /// Forgets the previous solution.
  void reset() { has_solution_ = false; }

  /// Solves one instance (see StructuredSolver::solve for the contract).
  const SolveResult<M>& solve(const MpcInstance<M>& instance, WarmStart start = WarmStart::cold) {
    problem_.validate(instance);
    const auto t0 = std::chrono::steady_clock::now();
    const int n = problem_.horizon();
    InputTrajectory<M> u0 = InputTrajectory<M>::Zero(M::nu, n);
    if (has_solution_ && start == WarmStart::shifted) {
      for (int k = 0; k < n; ++k) u0.col(k) = result_.u.col(std::min(k + 1, n - 1));
    } else if (has_solution_ && start == WarmStart::previous) {
      u0 = result_.u;
    }
    Ipopt::SmartPtr<detail::IpoptNlp<M>> nlp = new detail::IpoptNlp<M>(problem_, instance, u0);
    result_.message.clear();
    Ipopt::ApplicationReturnStatus code = Ipopt::Internal_Error;
    try {
      code = app_->OptimizeTNLP(Ipopt::SmartPtr<Ipopt::TNLP>(GetRawPtr(nlp)));
    } catch (const std::exception& e) {
      result_.message = std::string("exception during the solve: ") + e.what();
    }
    result_.iterations = IsValid(app_->Statistics()) ? app_->Statistics()->IterationCount() : 0;
    switch (code) {
      case Ipopt::Solve_Succeeded:
      case Ipopt::Solved_To_Acceptable_Level:
        result_.status = Status::converged;
        break;
      case Ipopt::Maximum_Iterations_Exceeded:
        result_.status = Status::max_iterations;
        result_.message = "IPOPT iteration cap reached";
        break;
      case Ipopt::Maximum_CpuTime_Exceeded:
        result_.status = Status::deadline;
        result_.message = "deadline reached";
        break;
      default:
        result_.status = Status::failed;
        if (result_.message.empty())
          result_.message = "IPOPT returned code " + std::to_string(code);
    }
    if (nlp->solution_.cols() == n) {
      result_.u = nlp->solution_;
    } else {
      result_.u = u0;
      result_.status = Status::failed;
    }
    problem_.rollout(instance.x0, result_.u, result_.x);
    result_.cost = problem_.cost(instance, result_.x, result_.u);
    result_.constraint_violation = problem_.max_road_violation(result_.x);
    result_.kkt_residual = nlp->nlp_error_;
    has_solution_ = result_.status != Status::failed;
    result_.solve_time =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return result_;
  }

 private:
  MpcProblem<M> problem_;
  Settings settings_;
  Ipopt::SmartPtr<Ipopt::IpoptApplication> app_;
  SolveResult<M> result_;
  bool has_solution_ = false;
};

}  // namespace hlmpc
