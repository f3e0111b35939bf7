// The command-line front end's extension point: a subcommand is one file
// in commands/ (a Command: its options, its outputs, its run) and one row
// of commands() (commands.cpp). main.cpp registers every row with CLI11,
// stages the output folder, runs the command and maps its outcome and
// errors to exit codes; nothing else knows the list.
#pragma once

#include <CLI/CLI.hpp>
#include <memory>
#include <chrono>
#include <string>
#include <utility>
#include <vector>

#include <sbv/scene/gltf_load.h>
#include <sbv/util/progress.h>

namespace sbv::cli {

// What every command reads of the global options, fixed once they are
// parsed (main.cpp) and passed down; there are no mutable globals.
struct Context {
  std::string command_line;   // recorded in results.json
  std::string image_options;  // the options that change an image, in every EXR
  LoadLimits load_limits;     // --allow-outside-uris
  ProgressStyle progress = ProgressStyle::lines;
  double max_memory_gib = 0.0;  // --max-memory; 0: 80 % of physical memory
  std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();  // the run time in results.json's "run"
};

// How a run ended; main maps it to the exit code (0, 1, 2).
enum class Outcome { ok, warning, failure };

// Where a command writes. `dir` (an --out folder) is staged and moved into
// place when the run ends with an outcome; it must not hold `inputs`.
// `files` ({option, path}) are written beside it, checked the same way.
struct Outputs {
  std::string dir;
  std::vector<std::string> inputs;
  std::vector<std::pair<std::string, std::string>> files;
};

class Command {
 public:
  virtual ~Command() = default;
  // Adds the command's options to `cmd`, bound to the command's members.
  virtual void add_options(CLI::App& cmd) = 0;
  // Where this run writes, known once the options are parsed.
  virtual Outputs outputs() const { return {}; }
  // Runs the command; `out` is the staged folder (empty without one).
  virtual Outcome run(const Context& ctx, const std::string& out) = 0;
};

// One subcommand: its name, its one-line help, and its command.
struct CommandRow {
  const char* name;
  const char* help;
  std::unique_ptr<Command> (*make)();
};

// Every subcommand, in the order --help lists them.
const std::vector<CommandRow>& commands();

}  // namespace sbv::cli
