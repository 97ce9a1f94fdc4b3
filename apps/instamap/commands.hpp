#pragma once
// The subcommands of the instamap CLI. Each takes the arguments after its
// name and returns the process exit status; errors are thrown.
#include <filesystem>
#include <string>
#include <vector>

namespace instamap::cli {

using ArgList = std::vector<std::string>;

int cmdSynth(const ArgList& args);
int cmdEval(const ArgList& args);
int cmdDemo(const ArgList& args);
int cmdRun(const ArgList& args);
int cmdTrainWeight(const ArgList& args);
int cmdView(const ArgList& args);

}  // namespace instamap::cli
