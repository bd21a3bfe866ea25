/// @file
/// Umbrella header: everything in hlmpc that needs no optional dependency.
#pragma once

#include "hlmpc/core/concepts.hpp"
#include "hlmpc/core/exceptions.hpp"
#include "hlmpc/core/numerical_diff.hpp"
#include "hlmpc/core/types.hpp"
#include "hlmpc/models/dynamic_bicycle.hpp"
#include "hlmpc/models/kinematic_bicycle.hpp"
