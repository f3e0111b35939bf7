// sbv: validate particle-splatting renderers against an exact reference.
// The front end: registers the subcommands of commands() (command.h),
// parses the command line, runs the chosen command into a staged output
// folder and maps the outcome to an exit code, as OpenImageIO's idiff
// does: 0 pass, 1 warning, 2 failure, 3 size mismatch, 4 file or usage
// error; 5 the output cannot be written, 6 internal error (docs/commands.md). Exit codes live here and nowhere else.
#include <tbb/global_control.h>
#include <tbb/version.h>
#include <unistd.h>

#include <glm/glm.hpp>
#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdio>
#include <exception>
#include <memory>
#include <new>

#include "cli_common.h"
#include "command.h"
#include <sbv/io/image_io.h>
#include <sbv/trace/reference.h>
#include <sbv/util/atomic_file.h>
#include <sbv/util/error.h>
#include <sbv/util/heap.h>
#include <sbv/util/version.h>

namespace {

using sbv::cli::Outcome;

constexpr int kExitOk = 0;
constexpr int kExitWarning = 1;   // a warning bound exceeded, or the run differs from the thresholds' run
constexpr int kExitFailure = 2;   // a bound exceeded, or a gate not computed
constexpr int kExitSize = 3;      // the candidate's size does not match the view
constexpr int kExitBadInput = 4;  // unreadable scene or image, bad option, bad thresholds file
constexpr int kExitOutput = 5;    // the output cannot be written (permissions, disk full)
constexpr int kExitInternal = 6;  // a bug, or out of memory despite the estimate

int exit_code(Outcome o) { return o == Outcome::ok ? kExitOk : o == Outcome::warning ? kExitWarning : kExitFailure; }

// The global options, accepted before or after the subcommand.
struct GlobalArgs {
  sbv::cli::Context ctx;
  int threads = 0;
  std::string progress = "auto";
  bool quiet = false;
};

void add_global_options(CLI::App& app, GlobalArgs* g) {
  app.add_option("--max-memory", g->ctx.max_memory_gib,
                 "Refuse runs estimated to need more than this many GiB (default: 80% of physical memory)")
      ->check(sbv::cli::kFinite & CLI::PositiveNumber);
  app.add_flag("--allow-outside-uris", g->ctx.load_limits.allow_outside_uris,
               "Let buffer and image URIs name files outside the scene's folder (default: only data: URIs and files below it)");
  app.add_option("--threads", g->threads, "Worker threads, 1 or more (default: all cores); output is the same for any count")
      ->check(CLI::PositiveNumber);
  app.add_option("--progress", g->progress,
                 "Progress of long work on stderr: auto (default: redrawn in place on a terminal, plain lines otherwise), lines, json "
                 "(one object per line) or none")
      ->check(CLI::IsMember({"auto", "lines", "json", "none"}));
  app.add_flag("--quiet", g->quiet, "No progress (--progress none)");
}

// The command line as results.json records it, and without what never
// changes an image (--out, --threads, --junit, --json, --progress, --shard,
// --reference-cache) as every EXR records it.
void record_command_line(int argc, char** argv, sbv::cli::Context* ctx) {
  for (int i = 0; i < argc; ++i) {
    const std::string arg = argv[i];
    ctx->command_line += (i ? " " : "") + arg;
    if (arg == "--out" || arg == "--threads" || arg == "--junit" || arg == "--progress" || arg == "--shard" || arg == "--reference-cache") {
      ++i;
      if (i < argc) ctx->command_line += " " + std::string(argv[i]);
      continue;
    }
    if (arg == "--json" || arg == "--quiet" || arg.rfind("--progress=", 0) == 0 || arg.rfind("--out=", 0) == 0 ||
        arg.rfind("--threads=", 0) == 0 || arg.rfind("--junit=", 0) == 0 || arg.rfind("--shard=", 0) == 0 ||
        arg.rfind("--reference-cache=", 0) == 0)
      continue;
    ctx->image_options += i == 0 ? std::string("sbv") : " " + arg;  // the same options from any path to sbv
  }
}

// Runs `cmd`: a command that writes a folder is staged and moved into
// place when the run ends with an outcome (also when a gate failed: the
// results say which); a folder holding one of the run's inputs is refused,
// not replaced, and files beside it (--junit) are checked the same way,
// before any work.
int run_command(sbv::cli::Command& cmd, const sbv::cli::Context& ctx) {
  const sbv::cli::Outputs o = cmd.outputs();
  sbv::check_output_paths(o.dir, o.inputs, o.files);
  if (o.dir.empty()) return exit_code(cmd.run(ctx, ""));
  sbv::OutputRun out(o.dir, o.inputs, "build: " + std::string(sbv::sbv_build_id()) + "\ncommand: " + ctx.command_line);
  const int rc = exit_code(cmd.run(ctx, out.path()));
  out.commit();
  return rc;
}

// Maps what a run threw to a message and an exit code. Library errors name
// an option by its API name (a field of the options, "particle_scale");
// the front end names the flag ("--particle-scale") where `cmd` or the
// global options have one.
int report_error(std::exception_ptr e, const CLI::App& cmd) {
  try {
    std::rethrow_exception(e);
  } catch (const sbv::Error& e) {
    std::string msg = e.what();
    std::string flag = "--" + e.where().path;
    std::replace(flag.begin(), flag.end(), '_', '-');
    const bool has_flag = cmd.get_option_no_throw(flag) || (cmd.get_parent() && cmd.get_parent()->get_option_no_throw(flag));
    if (e.where().file.empty() && !e.where().path.empty() && e.where().path[0] != '-' && has_flag)
      msg = sbv::format_error({"", flag}, e.detail());
    std::fprintf(stderr, "sbv: error: %s\n", sbv::printable(msg).c_str());
    if (e.kind() == sbv::ErrorKind::size) return kExitSize;
    return e.kind() == sbv::ErrorKind::output ? kExitOutput : kExitBadInput;
  } catch (const std::bad_alloc&) {
    std::fprintf(stderr, "sbv: error: out of memory; use a smaller --size, fewer --frames or fewer methods\n");
  } catch (const std::exception& e) {
    std::fprintf(stderr, "sbv: internal error: %s\n", sbv::printable(e.what()).c_str());
  }
  return kExitInternal;
}

std::string version_text(bool verbose) {
  std::string t = std::string("sbv ") + sbv::sbv_build_id();
  if (!verbose) return t;
  auto line = [&](const std::string& s) { t += "\n  " + s; };
  line(sbv::embree_version());
  line("oneTBB " + std::string(TBB_runtime_version()) + " (built with " TBB_VERSION_STRING ")");
  try {
    line(sbv::image_library_version() + " (" + sbv::image_module_path() + ")");
  } catch (const sbv::Error& e) {
    line(std::string("OpenImageIO: not loaded: ") + e.what());
  }
  line("GLM " + std::to_string(GLM_VERSION_MAJOR) + "." + std::to_string(GLM_VERSION_MINOR) + "." + std::to_string(GLM_VERSION_PATCH));
  line("nlohmann-json " + std::to_string(NLOHMANN_JSON_VERSION_MAJOR) + "." + std::to_string(NLOHMANN_JSON_VERSION_MINOR) + "." +
       std::to_string(NLOHMANN_JSON_VERSION_PATCH));
  line("CLI11 " CLI11_VERSION);
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  sbv::keep_freed_memory();
  sbv::back_heap_with_huge_pages();
  CLI::App app{"sbv - how wrong is a particle-splatting renderer, where, and at what cost"};
  app.require_subcommand(1);
  // --version: version, commit and build type; with --verbose also the
  // libraries' versions.
  const bool verbose = std::any_of(argv + 1, argv + argc, [](const char* a) { return std::string(a) == "--verbose"; });
  app.set_version_flag("--version", [verbose] { return version_text(verbose); });
  app.fallthrough();
  std::vector<std::pair<CLI::App*, std::unique_ptr<sbv::cli::Command>>> commands;
  for (const sbv::cli::CommandRow& row : sbv::cli::commands()) {
    commands.emplace_back(app.add_subcommand(row.name, row.help), row.make());
    commands.back().second->add_options(*commands.back().first);
  }
  GlobalArgs g;
  add_global_options(app, &g);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e) == 0 ? kExitOk : kExitBadInput;  // CLI11 printed the usage error
  }
  record_command_line(argc, argv, &g.ctx);
  g.ctx.progress = g.quiet ? sbv::ProgressStyle::quiet : sbv::progress_style(g.progress, ::isatty(2));
  std::unique_ptr<tbb::global_control> thread_limit;
  if (g.threads > 0) thread_limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(g.threads));
  for (auto& [sub, cmd] : commands)
    if (*sub) try {
        return run_command(*cmd, g.ctx);
      } catch (...) {
        return report_error(std::current_exception(), *sub);
      }
  return kExitOk;
}
