// docs/FORMATS.md against the files sedpack writes: the tables of that page (the first column of
// each, in backticks) must name exactly the columns, keys, arrays and properties that a real run,
// `sedpack analyze` and a small `sedpack sweep` write, so that neither the code nor the page can
// add or drop one without the other.
//
// How the page is read: a file's section starts at the one Markdown heading that holds the file
// name in backticks (`particles.csv`); the section's first table lists the columns (its later
// tables, by position, the nested objects of summary.json). Rows whose first cell holds no
// backticked name (the header and the |---| line) are skipped.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>
#include <regex>
#include <set>
#include <string>
#include <vector>

#include "cli_harness.hpp"

namespace sedpack::regression {
namespace {

using Names = std::vector<std::string>;

/// The cells of a Markdown table row "| a | b \| c | d |" (an escaped bar stays in its cell).
std::vector<std::string> table_cells(const std::string& row) {
  std::vector<std::string> cells;
  std::string cell;
  for (std::size_t k = 1; k < row.size(); ++k) {  // row[0] is the leading '|'
    if (row[k] == '|' && row[k - 1] != '\\') {
      cells.push_back(cell);
      cell.clear();
    } else {
      cell += row[k];
    }
  }
  return cells;
}

/// Every `name` in backticks in a piece of text, in order.
Names backticked(const std::string& text) {
  static const std::regex tick("`([^`]+)`");
  Names out;
  for (auto it = std::sregex_iterator(text.begin(), text.end(), tick); it != std::sregex_iterator();
       ++it) {
    out.push_back((*it)[1].str());
  }
  return out;
}

/// One documented row: the backticked names of its first cell, and all its cells.
struct DocRow {
  Names names;
  std::vector<std::string> cells;
};

class FormatsDoc {
 public:
  FormatsDoc() {
    const std::string text = slurp(kSourceDir / "docs" / "FORMATS.md");
    std::string line;
    for (const char c : text) {
      if (c == '\n') {
        lines_.push_back(line);
        line.clear();
      } else {
        line += c;
      }
    }
    if (!line.empty()) lines_.push_back(line);
    bool inside = false;  // in a ``` code block, where a "# comment" is no heading
    for (const std::string& l : lines_) {
      const bool fence = l.rfind("```", 0) == 0;
      if (fence) inside = !inside;
      code_.push_back(inside || fence);
    }
  }

  [[nodiscard]] bool empty() const { return lines_.empty(); }

  /// The rows of table `index` (0 = the first) of the section whose heading names `file` in
  /// backticks. Adds a failure (and returns nothing) if there is not exactly one such heading or
  /// the section has no such table.
  [[nodiscard]] std::vector<DocRow> table(const std::string& file, std::size_t index = 0) const {
    std::vector<std::size_t> headings;
    for (std::size_t k = 0; k < lines_.size(); ++k) {
      if (is_heading(k)) {
        const Names n = backticked(lines_[k]);
        if (std::find(n.begin(), n.end(), file) != n.end()) headings.push_back(k);
      }
    }
    if (headings.size() != 1) {
      ADD_FAILURE() << "docs/FORMATS.md: " << headings.size() << " headings name `" << file
                    << "`, expected exactly one";
      return {};
    }
    std::size_t seen = 0;
    for (std::size_t k = headings[0] + 1; k < lines_.size() && !is_heading(k); ++k) {
      if (!is_row(k) || (k > 0 && is_row(k - 1))) continue;  // not the first row of a table
      if (seen++ != index) continue;
      std::vector<DocRow> rows;
      for (std::size_t r = k; r < lines_.size() && is_row(r); ++r) {
        const std::vector<std::string> cells = table_cells(lines_[r]);
        if (cells.empty()) continue;
        Names names = backticked(cells[0]);
        if (!names.empty()) rows.push_back({std::move(names), cells});
      }
      return rows;
    }
    ADD_FAILURE() << "docs/FORMATS.md: the section of `" << file << "` has no table number "
                  << index + 1;
    return {};
  }

  /// The names of table `index` of `file`'s section, one per row (a row naming more than one
  /// is a failure here: these tables list one column or key per row).
  [[nodiscard]] Names names(const std::string& file, std::size_t index = 0) const {
    Names out;
    for (const DocRow& r : table(file, index)) {
      EXPECT_EQ(r.names.size(), 1u) << "docs/FORMATS.md, table of `" << file << "`: a row names "
                                    << r.names.size() << " columns: " << r.cells.at(0);
      out.push_back(r.names.front());
    }
    return out;
  }

 private:
  [[nodiscard]] bool is_heading(std::size_t k) const {
    return !code_[k] && !lines_[k].empty() && lines_[k][0] == '#';
  }
  [[nodiscard]] bool is_row(std::size_t k) const {
    return !code_[k] && !lines_[k].empty() && lines_[k][0] == '|';
  }

  std::vector<std::string> lines_;
  std::vector<bool> code_;  ///< line k is part of a ``` code block
};

/// The header of a CSV file, split at commas (sedpack's headers hold no quoted names here).
Names csv_header(const fs::path& p) {
  Names out;
  std::stringstream ss(first_line(p));
  for (std::string c; std::getline(ss, c, ',');) out.push_back(c);
  return out;
}

std::set<std::string> as_set(const Names& v) {
  return {v.begin(), v.end()};
}

/// a minus b, as a readable list.
std::string minus(const Names& a, const Names& b) {
  const std::set<std::string> sb = as_set(b);
  std::string out;
  for (const auto& x : a) {
    if (!sb.count(x)) out += (out.empty() ? "" : ", ") + x;
  }
  return out.empty() ? "(none)" : out;
}

/// Expects the documented names to be the written ones: the same set (each difference named),
/// and, where the order matters (CSV columns), the same order.
void expect_same(const Names& documented, const Names& written, const std::string& what,
                 bool ordered) {
  EXPECT_EQ(as_set(documented), as_set(written))
      << what << ": written but not in docs/FORMATS.md: " << minus(written, documented)
      << "; in docs/FORMATS.md but not written: " << minus(documented, written);
  if (ordered && as_set(documented) == as_set(written)) {
    EXPECT_EQ(documented, written) << what << ": the documented order differs from the file's";
  }
}

Names json_keys(const nlohmann::json& j) {
  Names out;
  for (const auto& [k, v] : j.items()) out.push_back(k);
  return out;
}

/// A tiny sedimentation with frames (run A, quiescent fluid), the same with the Stokes fluid and
/// an explicit slab below every mobile grain (run B: the two optional keys of summary.json,
/// "fluid" and "warnings", are there), and `sedpack analyze` of run A with that slab.
class Formats : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    tmp_ = new TempDir;
    const fs::path cfg = *tmp_ / "tiny.toml";
    // 300 steps with a frame every 2e-4 s (about 74 steps): the first frame, periodic ones and
    // the final one.
    write_text(cfg, tiny_config() + run_section(300) + "[output]\nframe_interval = 2e-4\n");
    const Outcome a = sedpack(*tmp_, {"run", cfg.string(), "--out", run_a().string(), "--quiet"});
    rc_a_ = a.code;
    err_ = a.err;
    // The Stokes grid needs cells of at least a grain's length 2b (5.6 mm) and 3 across.
    const Outcome b = sedpack(
        *tmp_, {"run", cfg.string(), "--out", run_b().string(), "--quiet", "--set",
                "fluid.model=stokes", "--set", "domain.width=0.018", "--set",
                "fluid.cell_size=0.006", "--set", kEmptySlab, "--set", "output.frame_interval=0"});
    rc_b_ = b.code;
    err_ += b.err;
    const Outcome an = sedpack(*tmp_, {"analyze", (run_a() / "particles.csv").string(), "--out",
                                       analysis().string(), "--quiet", "--set", kEmptySlab});
    rc_analyze_ = an.code;
    err_ += an.err;
    // The same state with triaxial grains: run A's particles.csv with a column c = 0.8 a.
    write_text(triaxial_csv(), with_column_c(slurp(run_a() / "particles.csv")));
    const Outcome tri = sedpack(
        *tmp_, {"analyze", triaxial_csv().string(), "--config", (run_a() / "config.toml").string(),
                "--out", analysis_triaxial().string(), "--quiet"});
    rc_analyze_triaxial_ = tri.code;
    err_ += tri.err;
  }
  /// particles.csv text with the column c = 0.8 a inserted after b.
  static std::string with_column_c(const std::string& text) {
    std::string out;
    std::size_t ia = 0, ib = 0;
    bool header = true;
    std::size_t from = 0;
    while (from < text.size()) {
      const std::size_t nl = text.find('\n', from);
      const std::string line = text.substr(from, nl - from);
      from = nl == std::string::npos ? text.size() : nl + 1;
      std::vector<std::string> f;
      std::size_t s0 = 0;
      for (std::size_t k = 0; k <= line.size(); ++k) {
        if (k == line.size() || line[k] == ',') {
          f.push_back(line.substr(s0, k - s0));
          s0 = k + 1;
        }
      }
      if (header) {
        ia = static_cast<std::size_t>(std::find(f.begin(), f.end(), "a") - f.begin());
        ib = static_cast<std::size_t>(std::find(f.begin(), f.end(), "b") - f.begin());
        f.insert(f.begin() + static_cast<std::ptrdiff_t>(ib) + 1, "c");
        header = false;
      } else if (f.size() > ib) {
        f.insert(f.begin() + static_cast<std::ptrdiff_t>(ib) + 1,
                 std::to_string(0.8 * std::stod(f[ia])));
      }
      for (std::size_t k = 0; k < f.size(); ++k) out += (k ? "," : "") + f[k];
      out += '\n';
    }
    return out;
  }
  static void TearDownTestSuite() {
    delete tmp_;
    tmp_ = nullptr;
  }

  void SetUp() override {
    ASSERT_FALSE(doc_.empty()) << "docs/FORMATS.md is missing or empty";
    ASSERT_EQ(rc_a_, 0) << err_;
    ASSERT_EQ(rc_b_, 0) << err_;
    ASSERT_EQ(rc_analyze_, 0) << err_;
  }

  static fs::path run_a() { return *tmp_ / "run"; }
  static fs::path run_b() { return *tmp_ / "stokes"; }
  static fs::path analysis() { return *tmp_ / "analysis"; }
  static fs::path triaxial_csv() { return *tmp_ / "triaxial.csv"; }
  static fs::path analysis_triaxial() { return *tmp_ / "analysis_triaxial"; }
  /// Documented summary keys less those written only for triaxial grains.
  static Names without_body_axes(Names n) {
    n.erase(std::remove(n.begin(), n.end(), "body_axes"), n.end());
    return n;
  }

  /// A slab that holds no mobile grain's centre: the base layer's height, below the fill.
  static constexpr const char* kEmptySlab = "analysis.slab=[0.0, 0.001]";

  static TempDir* tmp_;
  static int rc_a_, rc_b_, rc_analyze_, rc_analyze_triaxial_;
  static std::string err_;
  FormatsDoc doc_;
};
TempDir* Formats::tmp_ = nullptr;
int Formats::rc_a_ = -1;
int Formats::rc_b_ = -1;
int Formats::rc_analyze_triaxial_ = -1;
int Formats::rc_analyze_ = -1;
std::string Formats::err_;

TEST_F(Formats, EveryCsvColumnTheRunWritesIsDocumentedAndNoOther) {
  for (const char* file : {"particles.csv", "contacts.csv", "series.csv", "profile.csv"}) {
    SCOPED_TRACE(file);
    const Names written = csv_header(run_a() / file);
    ASSERT_FALSE(written.empty()) << file << " has no header";
    Names documented = doc_.names(file);
    if (std::string(file) == "particles.csv") {
      // c, the body-y semi-axis, is written only for a state with triaxial grains: documented,
      // and not in this spheroid run's file (test_io.cpp reads and writes it).
      const auto it = std::find(documented.begin(), documented.end(), "c");
      ASSERT_NE(it, documented.end()) << "particles.csv's optional column c is not documented";
      documented.erase(it);
    }
    expect_same(documented, written, file, /*ordered=*/true);
  }
}

TEST_F(Formats, AnalyzeWritesTheDocumentedColumnsOfContactsAndProfile) {
  for (const char* file : {"contacts.csv", "profile.csv"}) {
    SCOPED_TRACE(file);
    expect_same(doc_.names(file), csv_header(analysis() / file),
                std::string("analysis/") + file + " (documented with the run's)", true);
  }
}

TEST_F(Formats, EverySummaryKeyIsDocumentedAndEveryDocumentedKeyIsWritten) {
  // body_axes is written only for triaxial grains (AnalyzeOfTriaxialGrainsWritesBodyAxes).
  ASSERT_TRUE(as_set(doc_.names("summary.json")).count("body_axes"));
  const Names documented = without_body_axes(doc_.names("summary.json"));
  // Present only with the Stokes fluid ("fluid") or a warning ("warnings"): run A has neither,
  // run B has both.
  const Names optional = {"fluid", "warnings"};
  for (const auto& k : optional) {
    EXPECT_TRUE(as_set(documented).count(k))
        << "summary.json's optional key " << k << " is not documented";
  }
  const auto a = read_json(run_a() / "summary.json");
  Names expected_a;
  for (const auto& k : documented) {
    if (!as_set(optional).count(k)) expected_a.push_back(k);
  }
  expect_same(expected_a, json_keys(a), "summary.json of a quiescent run without warnings", false);
  const auto b = read_json(run_b() / "summary.json");
  expect_same(documented, json_keys(b), "summary.json of a Stokes run with a warning", false);
  // Chi of these prolate grains is a number, the config echo an object of sections.
  EXPECT_TRUE(a["chi"].is_number());
  EXPECT_TRUE(a["config"].is_object());
  EXPECT_TRUE(b["warnings"].is_array());
}

TEST_F(Formats, TheNestedObjectsOfSummaryJsonHaveTheDocumentedKeys) {
  // The tables after the first in the summary.json section: histograms, build, a stage, fluid,
  // structure.
  const auto b = read_json(run_b() / "summary.json");
  expect_same(doc_.names("summary.json", 1), json_keys(b["histograms"]), "summary.json histograms",
              false);
  for (const auto& [name, h] : b["histograms"].items()) {
    expect_same({"counts", "edges"}, json_keys(h), "summary.json histograms." + name, false);
  }
  expect_same(doc_.names("summary.json", 2), json_keys(b["build"]), "summary.json build", false);
  const Names stage_keys = doc_.names("summary.json", 3);
  for (const char* stage : {"fall", "arrival", "consolidation", "settle_wait"}) {
    ASSERT_TRUE(b["stages"].contains(stage)) << "no stage " << stage;
  }
  EXPECT_EQ(b["stages"].size(), 4u);
  for (const auto& [name, st] : b["stages"].items()) {
    expect_same(stage_keys, json_keys(st), "summary.json stages." + name, false);
  }
  expect_same(doc_.names("summary.json", 4), json_keys(b["fluid"]), "summary.json fluid", false);
  expect_same(doc_.names("summary.json", 5), json_keys(b["structure"]), "summary.json structure",
              false);
}

TEST_F(Formats, AnalyzeSummaryHasExactlyTheDocumentedKeys) {
  // With the empty slab, "warnings" is there too: every documented key is written.
  expect_same(without_body_axes(doc_.names("analysis/summary.json")),
              json_keys(read_json(analysis() / "summary.json")), "analysis/summary.json", false);
}

// sedpack analyze on a state with triaxial grains (a particles.csv with the column c) writes the
// documented keys, body_axes among them (no empty slab here, so no warnings), and each of its
// three entries has the documented fields.
TEST_F(Formats, AnalyzeOfTriaxialGrainsWritesBodyAxes) {
  ASSERT_EQ(rc_analyze_triaxial_, 0) << err_;
  const auto j = read_json(analysis_triaxial() / "summary.json");
  Names expected = doc_.names("analysis/summary.json");
  expected.erase(std::remove(expected.begin(), expected.end(), "warnings"), expected.end());
  expect_same(expected, json_keys(j), "analysis/summary.json of triaxial grains", false);
  ASSERT_TRUE(j["body_axes"].is_array());
  ASSERT_EQ(j["body_axes"].size(), 3U);
  const char* axes[] = {"x", "y", "z"};
  for (std::size_t k = 0; k < 3; ++k) {
    const auto& e = j["body_axes"][k];
    EXPECT_EQ(e["axis"], axes[k]);
    expect_same({"axis", "chi", "s2", "qzz", "director"}, json_keys(e), "a body_axes entry", false);
    EXPECT_TRUE(e["chi"].is_number());
  }
  EXPECT_TRUE(j["packing_fraction"].is_number());
}

TEST_F(Formats, EveryVtuPointArrayIsDocumentedWithItsTypeAndComponents) {
  const fs::path frame = run_a() / "frames" / "frame_000000.vtu";
  ASSERT_TRUE(fs::is_regular_file(frame));
  std::string header = slurp(frame);
  header = header.substr(0, header.find("<AppendedData"));  // the XML part; the rest is binary
  const auto from = header.find("<PointData"), to = header.find("</PointData>");
  ASSERT_NE(from, std::string::npos);
  ASSERT_NE(to, std::string::npos);
  const std::string point_data = header.substr(from, to - from);
  static const std::regex array(
      R"re(<DataArray type="(\w+)" Name="(\w+)" NumberOfComponents="(\d+)")re");
  std::map<std::string, std::pair<std::string, std::string>> written;  // name -> type, components
  Names written_names;
  for (auto it = std::sregex_iterator(point_data.begin(), point_data.end(), array);
       it != std::sregex_iterator(); ++it) {
    written[(*it)[2].str()] = {(*it)[1].str(), (*it)[3].str()};
    written_names.push_back((*it)[2].str());
  }
  ASSERT_FALSE(written_names.empty());
  const std::vector<DocRow> rows = doc_.table("frames/frame_NNNNNN.vtu");
  Names documented;
  for (const DocRow& r : rows) documented.push_back(r.names.front());
  expect_same(documented, written_names, "VTU point data", /*ordered=*/false);
  // The meaning cell starts with "TYPE, N component(s)".
  static const std::regex kind(R"(^\s*(\w+), (\d+) components?)");
  for (const DocRow& r : rows) {
    const auto w = written.find(r.names.front());
    if (w == written.end()) continue;  // reported above
    ASSERT_GE(r.cells.size(), 3u);
    std::smatch m;
    ASSERT_TRUE(std::regex_search(r.cells[2], m, kind))
        << "VTU array " << r.names.front() << ": the meaning should start with its type and "
        << "components, got: " << r.cells[2];
    EXPECT_EQ(m[1].str(), w->second.first) << "type of VTU array " << r.names.front();
    EXPECT_EQ(m[2].str(), w->second.second) << "components of VTU array " << r.names.front();
  }
}

TEST_F(Formats, EveryXyzPropertyIsDocumentedWithItsColumnCount) {
  const auto lines = lines_of(run_a() / "packing.xyz");
  ASSERT_GE(lines.size(), 2u);
  static const std::regex props(R"(Properties=(\S+))");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(lines[1], m, props)) << lines[1];
  // name:type:count triples
  Names fields;
  std::stringstream ss(m[1].str());
  for (std::string f; std::getline(ss, f, ':');) fields.push_back(f);
  ASSERT_EQ(fields.size() % 3, 0u) << m[1].str();
  Names written;
  std::map<std::string, std::string> count;
  for (std::size_t k = 0; k < fields.size(); k += 3) {
    written.push_back(fields[k]);
    count[fields[k]] = fields[k + 2];
  }
  const std::vector<DocRow> rows = doc_.table("packing.xyz");
  Names documented;
  for (const DocRow& r : rows) documented.push_back(r.names.front());
  expect_same(documented, written, "packing.xyz Properties", /*ordered=*/true);
  static const std::regex columns(R"(^\s*(\d+) columns?)");
  for (const DocRow& r : rows) {
    if (!count.count(r.names.front())) continue;
    ASSERT_GE(r.cells.size(), 3u);
    std::smatch c;
    ASSERT_TRUE(std::regex_search(r.cells[2], c, columns))
        << "xyz property " << r.names.front() << ": the meaning should start with its column "
        << "count, got: " << r.cells[2];
    EXPECT_EQ(c[1].str(), count[r.names.front()]) << "columns of xyz property " << r.names.front();
  }
}

TEST_F(Formats, EveryFileInTheRunFolderIsDocumented) {
  Names documented;
  for (const DocRow& r : doc_.table("sedpack run")) {
    documented.insert(documented.end(), r.names.begin(), r.names.end());
  }
  const std::set<std::string> doc = as_set(documented);
  ASSERT_TRUE(doc.count("frames/frame_NNNNNN.vtu"));
  std::set<std::string> present;
  for (const auto& e : fs::directory_iterator(run_a())) {
    const std::string name = e.path().filename().string();
    if (e.is_directory()) {
      EXPECT_EQ(name, "frames") << "an undocumented folder in the run folder";
      for (const auto& f : fs::directory_iterator(e.path())) {
        EXPECT_TRUE(
            std::regex_match(f.path().filename().string(), std::regex(R"(frame_\d{6}\.vtu)")))
            << "an undocumented file in frames/: " << f.path().filename();
      }
      continue;
    }
    present.insert(name);
    EXPECT_TRUE(doc.count(name)) << "the run folder holds " << name
                                 << ", which docs/FORMATS.md does not list";
  }
  for (const auto& d : doc) {
    if (d == "NAME.superseded" || d == "frames/frame_NNNNNN.vtu") continue;  // not in every run
    EXPECT_TRUE(present.count(d)) << "docs/FORMATS.md lists " << d
                                  << ", which the run did not write";
  }
}

TEST(FormatsSweep, SweepTablesHaveTheDocumentedColumns) {
  const FormatsDoc doc;
  ASSERT_FALSE(doc.empty());
  TempDir tmp;
  // Two cases: one aspect ratio, two seeds, 200 steps each.
  write_text(tmp / "base.toml", tiny_config() + run_section(200));
  write_text(tmp / "tiny.toml",
             "base = \"base.toml\"\n[grid]\n\"particles.aspect_ratio\" = [0.6]\n"
             "\"run.seed\" = [1, 2]\n");
  const fs::path out = tmp / "out";
  const Outcome r = sedpack(tmp, {"sweep", (tmp / "tiny.toml").string(), "--out", out.string(),
                                  "--jobs", "1", "--quiet"});
  ASSERT_EQ(r.code, 0) << r.err;
  const Names keys = {"particles.aspect_ratio", "run.seed"};
  const auto expand = [](const Names& documented, const Names& swept) {
    Names cols;
    for (const auto& c : documented) {
      if (c == "<swept key>") {
        cols.insert(cols.end(), swept.begin(), swept.end());
      } else {
        cols.push_back(c);
      }
    }
    return cols;
  };

  expect_same(expand(doc.names("cases.csv"), keys), csv_header(out / "cases.csv"), "cases.csv",
              true);

  const Names results_doc = doc.names("results.csv");
  expect_same(expand(results_doc, keys), csv_header(out / "results.csv"), "results.csv", true);

  // results_mean.csv: <figure>_mean and <figure>_sem for every figure of results.csv, that is
  // every documented column of results.csv but the swept keys and `case`.
  Names figures;
  for (const auto& c : results_doc) {
    if (c != "<swept key>" && c != "case") figures.push_back(c);
  }
  // The two placeholders expand together, at the first of them, into the file's pairs.
  const Names mean_rows = doc.names("results_mean.csv");
  const bool has_mean = as_set(mean_rows).count("<figure>_mean") > 0;
  const bool has_sem = as_set(mean_rows).count("<figure>_sem") > 0;
  Names mean_doc;
  bool expanded = false;
  for (const auto& c : mean_rows) {
    if (c != "<figure>_mean" && c != "<figure>_sem") {
      mean_doc.push_back(c);
    } else if (!expanded) {
      expanded = true;
      for (const auto& f : figures) {
        if (has_mean) mean_doc.push_back(f + "_mean");
        if (has_sem) mean_doc.push_back(f + "_sem");
      }
    }
  }
  expect_same(expand(mean_doc, {"particles.aspect_ratio"}), csv_header(out / "results_mean.csv"),
              "results_mean.csv", true);
  for (const char* dir :
       {"particles.aspect_ratio=0.6__run.seed=1", "particles.aspect_ratio=0.6__run.seed=2"}) {
    EXPECT_TRUE(fs::is_regular_file(out / dir / "run.log")) << dir;
    EXPECT_TRUE(fs::is_regular_file(out / dir / "summary.json")) << dir;
  }
}

}  // namespace
}  // namespace sedpack::regression
