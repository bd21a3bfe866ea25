// The evaluation of the paper scenario with the active-set solver, compiled once.
#include "programs/evaluation_pair.hxx"

template hlmpc::Evaluation
programs::evaluate_pair<hlmpc::LaneChangeScenario, hlmpc::ActiveSetSolver<programs::Car>>(
    const programs::EvaluationRequest&, const hlmpc::LaneChangeScenario::Settings&);
