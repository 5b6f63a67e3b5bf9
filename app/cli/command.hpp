#pragma once
// Shared plumbing of gimballab-cli commands: exit codes, error lines and JSON output
// (docs/CLI.md). Each command lives in its own cmd_<name>.cpp with an add<Name>().
#include <CLI/CLI.hpp>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "core/recording.hpp"
#include "core/result.hpp"

namespace gimballab::cli {

constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;
constexpr int kExitUsage = 2;

/// The exit code the selected command sets in its callback.
int& exitCode();

/// Prints the contract's one-line `error: ...` to stderr and returns kExitFailure.
int reportError(const std::string& message);
/// Same for bad usage (exit 2).
int reportUsage(const std::string& message);

/// Prints a JSON object on stdout (one object, pretty-printed, newline-terminated).
void printJson(const nlohmann::json& j);

/// Parses repeated `--param k=v` options into a map; returns an error message on bad form.
std::string parseParams(const std::vector<std::string>& items, std::map<std::string, double>& out);

/// The command-line flag that fixes an error of kind Units or Rate (" (pass --from-units ...)"),
/// empty for other kinds. Core messages never name CLI flags; the CLI adds them.
std::string cliHint(const core::Error& e);

/// Loads a command's recording input with its `--from-units ACC,GYR` and `--rate-hz` options
/// (empty / 0: not given). On failure prints the contract's error line, sets `exit_code`
/// (2 for a malformed option, 1 for an unreadable file) and returns nullopt.
std::optional<core::Recording> loadInput(const std::string& file, const std::string& from_units, double rate_hz,
                                         int& exit_code);

// Command registrars (one per cmd_*.cpp).
void addProtocols(CLI::App& app);
void addSimulate(CLI::App& app);
void addReport(CLI::App& app);
void addDemo(CLI::App& app);
void addInfo(CLI::App& app);
void addConvert(CLI::App& app);
void addOrient(CLI::App& app);
void addBroad(CLI::App& app);
void addFilters(CLI::App& app);
void addTune(CLI::App& app);
void addBench(CLI::App& app);
void addCalibrate(CLI::App& app);
void addApplyCal(CLI::App& app);
void addEvaluate(CLI::App& app);
void addAlign(CLI::App& app);
void addSession(CLI::App& app);
void addGimbalCal(CLI::App& app);
void addNoise(CLI::App& app);

}  // namespace gimballab::cli
