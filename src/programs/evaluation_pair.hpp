// The evaluation of one (scenario, solver) pair. Declared here for the dispatch in
// evaluation.cpp; defined in evaluation_pair.hxx and instantiated once per pair, each in a
// translation unit of its own (evaluation_<scenario>_<solver>.cpp).
#pragma once

#include "hlmpc/closed_loop/evaluation.hpp"
#include "programs/evaluation.hpp"

namespace programs {

/// The evaluation of the request in scenario family Sc (its curriculum's settings) with solver S.
template <class Sc, class S>
hlmpc::Evaluation evaluate_pair(const EvaluationRequest& r,
                                const typename Sc::Settings& curriculum_settings);

}  // namespace programs
