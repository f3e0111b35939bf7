// Progress on stderr: the printer's three styles against a clock we set,
// its ETA, and that it never goes backwards.
#include <sbv/util/error.h>
#include <sbv/util/progress.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <sstream>
#include <string>
#include <vector>

namespace sbv {
namespace {

// What a printer wrote, through a temporary file.
struct Captured {
  std::FILE* f = std::tmpfile();
  ~Captured() { std::fclose(f); }
  std::string text() {
    std::fflush(f);
    std::rewind(f);
    std::string s;
    char b[4096];
    size_t n;
    while ((n = std::fread(b, 1, sizeof b, f)) > 0) s.append(b, n);
    return s;
  }
  std::vector<std::string> lines() {
    std::vector<std::string> out;
    std::istringstream in(text());
    for (std::string l; std::getline(in, l);) out.push_back(l);
    return out;
  }
};

TEST(Progress, LinesShowDoneTotalElapsedAndEta) {
  Captured c;
  double now = 100.0;
  {
    ProgressPrinter p("validate", ProgressStyle::lines, c.f, [&] { return now; });
    p({0, 4, "frame 1/4, t = 0", "reference"});
    now += 10.0;
    p({1, 4, "frame 2/4, t = 0.5", "methods"});  // 10 s for 1 of 4: 30 s to go
    now += 20.0;
    p({4, 4, "", ""});
  }
  const std::vector<std::string> l = c.lines();
  ASSERT_EQ(l.size(), 3u) << c.text();
  EXPECT_EQ(l[0], "validate: 0/4 done, frame 1/4, t = 0 [reference] · 0.0 s elapsed");
  EXPECT_EQ(l[1], "validate: 1/4 done, frame 2/4, t = 0.5 [methods] · 10.0 s elapsed, ETA 30.0 s");
  EXPECT_EQ(l[2], "validate: 4/4 done · 30.0 s elapsed");
}

TEST(Progress, JsonLinesParseAndNeverGoBackwards) {
  Captured c;
  double now = 0.0;
  {
    ProgressPrinter p("pareto", ProgressStyle::json, c.f, [&] { return now; });
    for (size_t d : {0, 1, 3, 2, 5}) {  // 2 after 3: shown as 3
      now += 1.0;
      p({d, 5, "point", "timing"});
    }
  }
  size_t last = 0;
  int n = 0;
  for (const std::string& line : c.lines()) {
    const nlohmann::json j = nlohmann::json::parse(line);
    EXPECT_EQ(j["task"], "pareto");
    EXPECT_GE(j["done"].get<size_t>(), last);
    last = j["done"].get<size_t>();
    EXPECT_EQ(j["total"], 5);
    if (last == 0) EXPECT_TRUE(j["eta_s"].is_null());
    else EXPECT_TRUE(j["eta_s"].is_number());
    ++n;
  }
  EXPECT_EQ(n, 5);
  EXPECT_EQ(last, 5u);
}

TEST(Progress, TerminalRedrawsOneLineAndEndsIt) {
  Captured c;
  {
    ProgressPrinter p("render", ProgressStyle::terminal, c.f, [] { return 0.0; });
    p({1, 3, "frame 1/3", ""});
    p({2, 3, "frame 2/3", ""});
  }  // left open: the destructor ends the line
  const std::string t = c.text();
  EXPECT_EQ(t.rfind("\rrender: 1/3 done, frame 1/3", 0), 0u) << t;
  EXPECT_NE(t.find("\rrender: 2/3 done, frame 2/3"), std::string::npos);
  EXPECT_EQ(std::count(t.begin(), t.end(), '\n'), 1);
  EXPECT_EQ(t.back(), '\n');
}

TEST(Progress, QuietPrintsNothingAndStylesAreChecked) {
  Captured c;
  {
    ProgressPrinter p("validate", ProgressStyle::quiet, c.f);
    p({1, 2, "frame", ""});
  }
  EXPECT_EQ(c.text(), "");
  EXPECT_EQ(progress_style("auto", true), ProgressStyle::terminal);
  EXPECT_EQ(progress_style("auto", false), ProgressStyle::lines);
  EXPECT_EQ(progress_style("none", true), ProgressStyle::quiet);
  EXPECT_THROW(progress_style("loud", true), Error);
  EXPECT_EQ(format_duration(5.04), "5.0 s");
  EXPECT_EQ(format_duration(245), "4 min 05 s");
  EXPECT_EQ(format_duration(3720), "1 h 02 min");
}

}  // namespace
}  // namespace sbv
