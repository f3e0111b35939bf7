#include <sbv/util/progress.h>

#include <sbv/util/error.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>

namespace sbv {

ProgressStyle progress_style(const std::string& name, bool on_terminal) {
  if (name == "auto") return on_terminal ? ProgressStyle::terminal : ProgressStyle::lines;
  if (name == "lines") return ProgressStyle::lines;
  if (name == "json") return ProgressStyle::json;
  if (name == "none") return ProgressStyle::quiet;
  throw Error({"", "progress"}, "expected auto, lines, json or none; got \"" + name + "\"");
}

std::string format_duration(double s) {
  char b[64];
  if (!(s >= 0) || !std::isfinite(s)) return "?";
  if (s < 60) {
    std::snprintf(b, sizeof b, "%.1f s", s);
  } else if (s < 3600) {
    const long t = std::lround(s);
    std::snprintf(b, sizeof b, "%ld min %02ld s", t / 60, t % 60);
  } else {
    const long t = std::lround(s / 60);
    std::snprintf(b, sizeof b, "%ld h %02ld min", t / 60, t % 60);
  }
  return b;
}

namespace {
double steady_seconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
}  // namespace

ProgressPrinter::ProgressPrinter(std::string task, ProgressStyle style, std::FILE* out, std::function<double()> clock)
    : task_(std::move(task)), style_(style), out_(out), clock_(clock ? std::move(clock) : steady_seconds), start_(clock_()) {}

ProgressPrinter::~ProgressPrinter() {
  if (line_open_) std::fputc('\n', out_);
}

ProgressFn ProgressPrinter::fn() {
  return [this](const Progress& p) { (*this)(p); };
}

void ProgressPrinter::operator()(const Progress& p) {
  if (style_ == ProgressStyle::quiet) return;
  std::lock_guard<std::mutex> lock(mutex_);
  done_ = std::max(done_, p.done);
  const double elapsed = clock_() - start_;
  const bool known = p.total > 0 && done_ > 0;
  const double eta = known ? elapsed / double(done_) * double(p.total - std::min(done_, p.total)) : NAN;
  if (style_ == ProgressStyle::json) {
    nlohmann::json j = {{"task", task_}, {"done", done_}, {"total", p.total}, {"item", p.item}, {"stage", p.stage},
                        {"elapsed_s", elapsed}, {"eta_s", known ? nlohmann::json(eta) : nlohmann::json(nullptr)}};
    std::fprintf(out_, "%s\n", j.dump().c_str());
  } else {
    std::string text = task_ + ": ";
    if (p.total) text += std::to_string(done_) + "/" + std::to_string(p.total) + " done";
    if (!p.item.empty()) text += (p.total ? ", " : "") + p.item;
    if (!p.stage.empty()) text += " [" + p.stage + "]";
    text += " · " + format_duration(elapsed) + " elapsed";
    if (known && done_ < p.total) text += ", ETA " + format_duration(eta);
    if (style_ == ProgressStyle::terminal) {
      std::fprintf(out_, "\r%s\033[K", text.c_str());  // redrawn in place
      line_open_ = true;
      if (p.total && done_ >= p.total) {
        std::fputc('\n', out_);
        line_open_ = false;
      }
    } else {
      std::fprintf(out_, "%s\n", text.c_str());
    }
  }
  std::fflush(out_);
}

}  // namespace sbv
