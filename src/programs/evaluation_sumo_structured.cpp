// The evaluation of the sumo scenario with the structured solver, compiled once.
#include "hlmpc/sumo/sumo_scenario.hpp"
#include "programs/evaluation_pair.hxx"

template hlmpc::Evaluation
programs::evaluate_pair<hlmpc::SumoLaneChangeScenario, hlmpc::StructuredSolver<programs::Car>>(
    const programs::EvaluationRequest&, const hlmpc::SumoLaneChangeScenario::Settings&);
