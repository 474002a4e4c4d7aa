#pragma once
/// PlannerConfig as a small text file, so that a plan made from a job.yaml (Python) can be rerun by a
/// C++ cell controller with exactly the same settings. One `key value...` per line, SI units; numbers
/// round-trip exactly (17 significant digits); the robot is written as its builtin name or its URDF.

#include <freecover/planner.hpp>

#include <string>

namespace freecover {

/// The text form of `config`.
std::string config_to_text(const PlannerConfig& config);

/// Parses the text form; throws InvalidInputError naming `source`, the line and the key at fault.
PlannerConfig config_from_text(const std::string& text, const std::string& source = "planner config");

/// Writes config_to_text(config) to `path`; throws InvalidInputError if the file cannot be written.
void save_config(const PlannerConfig& config, const std::string& path);

/// Reads a file written by save_config; throws InvalidInputError naming the file, line and key.
PlannerConfig load_config(const std::string& path);

}  // namespace freecover
