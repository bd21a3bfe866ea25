// The programs' policy files: read, written and interpreted in one translation unit
// (policies.cpp), so that nlohmann's JSON parser and writer, which cost about 10 s of compile time
// in every file that calls them, are compiled once for all the programs. The files that only run
// a policy include options.hpp, which declares what they need without the JSON.
#pragma once

#include <filesystem>

#include "hlmpc/io/policy_file.hpp"
#include "hlmpc/mpc/actuation.hpp"
#include "programs/run_config.hpp"

namespace programs {

/// hlmpc::load_policy, compiled once.
hlmpc::PolicyFile read_policy_file(const std::filesystem::path& path);

/// hlmpc::save_policy, compiled once.
void write_policy_file(const std::filesystem::path& path, const hlmpc::PolicyFile& file);

/// hlmpc::save_policy_without_optimiser, compiled once.
void write_policy_file_without_optimiser(const std::filesystem::path& path,
                                         const hlmpc::PolicyFile& file);

/// The goal a policy file was trained with (its training record's "goal"; static when the file
/// does not say).
Goal goal_of(const hlmpc::PolicyFile& file);

/// The plant a policy file was trained in (its training record's "plant"; ideal when the file
/// does not say, as every file written before the plant existed).
hlmpc::PlantKind plant_of(const hlmpc::PolicyFile& file);

/// The actuation a policy file was trained with (its training record's "mpc"; "paper" when the
/// file does not say, as every file written before input-rate bounds existed).
hlmpc::Actuation actuation_of(const hlmpc::PolicyFile& file);

}  // namespace programs
