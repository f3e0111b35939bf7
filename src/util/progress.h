// Progress of long work: the library reports events (how many items are
// done of how many, what is being worked on, at which stage), the front
// end shows them (ProgressPrinter): redrawn in place on a terminal, one
// plain line per event otherwise, or one JSON object per line.
#pragma once

#include <sbv/util/api.h>

#include <cstdio>
#include <functional>
#include <mutex>
#include <string>

namespace sbv {
SBV_API_BEGIN

struct Progress {
  size_t done = 0;    // items finished
  size_t total = 0;   // items in all (0: unknown)
  std::string item;   // what is being worked on ("frame 3/5, t = 1.54")
  std::string stage;  // where in it ("reference", "methods")
};
using ProgressFn = std::function<void(const Progress&)>;

enum class ProgressStyle { terminal, lines, json, quiet };

// `--progress auto|lines|json|none`: auto is terminal on a terminal, lines
// otherwise. Throws sbv::Error on field "progress" for another name.
ProgressStyle progress_style(const std::string& name, bool on_terminal);

// "12.3 s", "4 min 05 s", "1 h 02 min".
std::string format_duration(double seconds);

// Shows the events of one task ("validate") on `out`, with the time since
// the printer was made and an ETA (elapsed / done x remaining, from the
// second event on). Events are shown in order: one that reports fewer
// items done than an earlier one is shown with the earlier count. Safe to
// call from several threads (the reference reports rows from each).
class ProgressPrinter {
 public:
  ProgressPrinter(std::string task, ProgressStyle style, std::FILE* out = stderr, std::function<double()> clock = {});
  ~ProgressPrinter();  // ends a line left open on a terminal
  ProgressPrinter(const ProgressPrinter&) = delete;
  ProgressPrinter& operator=(const ProgressPrinter&) = delete;

  void operator()(const Progress& p);
  ProgressFn fn();  // this printer as a callback (it must outlive the callback)

 private:
  std::string task_;
  ProgressStyle style_;
  std::FILE* out_;
  std::function<double()> clock_;
  double start_ = 0;
  size_t done_ = 0;
  bool line_open_ = false;
  std::mutex mutex_;
};

SBV_API_END
}  // namespace sbv
