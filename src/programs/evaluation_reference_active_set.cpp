// The evaluation of the reference scenario with the active-set solver, compiled once.
#include "programs/evaluation_pair.hxx"

template hlmpc::Evaluation
programs::evaluate_pair<hlmpc::ReferenceScenario, hlmpc::ActiveSetSolver<programs::Car>>(
    const programs::EvaluationRequest&, const hlmpc::ReferenceScenario::Settings&);
