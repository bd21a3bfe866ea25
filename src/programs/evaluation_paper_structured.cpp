// The evaluation of the paper scenario with the structured solver, compiled once.
#include "programs/evaluation_pair.hxx"

template hlmpc::Evaluation
programs::evaluate_pair<hlmpc::LaneChangeScenario, hlmpc::StructuredSolver<programs::Car>>(
    const programs::EvaluationRequest&, const hlmpc::LaneChangeScenario::Settings&);
