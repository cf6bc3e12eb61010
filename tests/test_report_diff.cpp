// The field-by-field comparison behind `pwsim diff` and the golden
// regression (algorithms/run/report_diff.hpp).
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "errors.hpp"
#include "report_diff.hpp"

using namespace pwsim;
using nlohmann::json;

namespace {

json report() {
  return json::parse(R"({"pwsim_version": "0.1.0", "variant": "5",
    "time_s": {"rotation": 0.25, "compositing": 0.5, "total": 0.75},
    "router": {"messages": 44564, "collisions": 100},
    "view_deg": [30.0, 20.0, 0.0],
    "nodes_per_pe": {"after_balancing": [1, 2, 3, 4]},
    "skipped_stages": [{"stage": "a", "why": "b"}],
    "wall_s": 0.4})");
}

Tolerances tol(double rel, std::vector<ToleranceRule> rules = {}) { return Tolerances{rel, std::move(rules)}; }

const FieldDiff& only(const ReportDiff& d) {
  EXPECT_EQ(d.fields.size(), 1u);
  return d.fields.at(0);
}

} // namespace

TEST(ReportDiff, EqualDocumentsHaveNoDifferences) {
  const ReportDiff d = diff_json(report(), report(), tol(0));
  EXPECT_TRUE(d.fields.empty());
  EXPECT_TRUE(d.within_tolerance());
  // Leaves: version, variant, 3 times, 2 router, view_deg (one), the
  // per-PE array (one), 2 skipped-stage strings, wall_s.
  EXPECT_EQ(d.compared, 12u);
  EXPECT_NE(format_diff(d, "A", "B").find("agree within tolerance"), std::string::npos);
}

TEST(ReportDiff, ANumberBeyondItsToleranceDiffers) {
  json b = report();
  b["time_s"]["total"] = 0.76;
  const ReportDiff d = diff_json(report(), b, tol(1e-3));
  const FieldDiff& f = only(d);
  EXPECT_EQ(f.path, "time_s.total");
  EXPECT_EQ(f.kind, FieldDiff::Kind::changed);
  ASSERT_TRUE(f.rel_change);
  EXPECT_NEAR(*f.rel_change, 0.01 / 0.76, 1e-12);
  EXPECT_FALSE(f.within);
  EXPECT_FALSE(d.within_tolerance());
  const std::string text = format_diff(d, "A", "B");
  EXPECT_NE(text.find("! time_s.total: 0.75 -> 0.76 (relative change +0.0132, tolerance 0.001)"), std::string::npos)
      << text;
  EXPECT_NE(text.find("differ: 1 beyond tolerance"), std::string::npos) << text;
  // The same change within a larger tolerance: reported, but agreeing.
  const ReportDiff loose = diff_json(report(), b, tol(0.02));
  EXPECT_TRUE(only(loose).within);
  EXPECT_TRUE(loose.within_tolerance());
  EXPECT_NE(format_diff(loose, "A", "B").find("~ time_s.total"), std::string::npos);
}

// A number that falls is as far off as one that rises: the tolerance
// bounds the size of the relative change (a signed comparison would let
// every decrease through, in the golden regression too).
TEST(ReportDiff, ANumberThatFallsBeyondItsToleranceDiffers) {
  json b = report();
  b["time_s"]["total"] = 0.74; // report()'s 0.75, 1.3 % lower
  const ReportDiff d = diff_json(report(), b, tol(1e-3));
  const FieldDiff& f = only(d);
  ASSERT_TRUE(f.rel_change);
  EXPECT_LT(*f.rel_change, 0);
  EXPECT_FALSE(f.within);
  EXPECT_FALSE(d.within_tolerance());
  EXPECT_TRUE(diff_json(report(), b, tol(0.02)).within_tolerance());
}

TEST(ReportDiff, CountsCompareExactlyAtToleranceZero) {
  json b = report();
  b["router"]["messages"] = 44565;
  EXPECT_FALSE(diff_json(report(), b, tol(0)).within_tolerance());
  // Relative change 1 / 44565 = 2.2e-5.
  EXPECT_TRUE(diff_json(report(), b, tol(1e-4)).within_tolerance());
}

TEST(ReportDiff, KeysInOneDocumentOnly) {
  json b = report();
  b.erase("variant");
  b["rerun"] = {{"scene", {{"render", {{"slack", 4}}}}}, {"set", json::array()}};
  const ReportDiff d = diff_json(report(), b, tol(1));
  ASSERT_EQ(d.fields.size(), 2u);
  EXPECT_EQ(d.count(FieldDiff::Kind::only_in_a), 1u);
  EXPECT_EQ(d.count(FieldDiff::Kind::only_in_b), 1u);
  EXPECT_FALSE(d.within_tolerance()); // whatever the tolerance
  const std::string text = format_diff(d, "A.json", "B.json");
  EXPECT_NE(text.find("- variant: \"5\" (only in A.json)"), std::string::npos) << text;
  // A subtree in one only: one line, by its path.
  EXPECT_NE(text.find("+ rerun: an object of 2 keys (only in B.json)"), std::string::npos) << text;
  // Every field under it ignored: nothing to report.
  const ReportDiff ig = diff_json(report(), b, tol(1, {{"rerun.*", std::nullopt}, {"variant", std::nullopt}}));
  EXPECT_TRUE(ig.within_tolerance());
  EXPECT_TRUE(ig.fields.empty());
}

TEST(ReportDiff, ANumberArrayIsOneField) {
  json b = report();
  b["nodes_per_pe"]["after_balancing"] = {1, 5, 3, 2};
  const ReportDiff d = diff_json(report(), b, tol(0));
  const FieldDiff& f = only(d);
  EXPECT_EQ(f.path, "nodes_per_pe.after_balancing");
  EXPECT_EQ(f.detail, "2 of 4 numbers differ, the largest at [1]");
  EXPECT_EQ(f.a, "2");
  EXPECT_EQ(f.b, "5");
  b["nodes_per_pe"]["after_balancing"] = {1, 2};
  EXPECT_EQ(only(diff_json(report(), b, tol(1))).detail, "4 -> 2 numbers");
  EXPECT_FALSE(diff_json(report(), b, tol(1)).within_tolerance());
}

TEST(ReportDiff, StringsAndTypesCompareExactly) {
  json b = report();
  b["skipped_stages"][0]["why"] = "c";
  b["router"]["collisions"] = "100";
  const ReportDiff d = diff_json(report(), b, tol(1));
  ASSERT_EQ(d.fields.size(), 2u);
  EXPECT_EQ(d.fields[0].path, "router.collisions");
  EXPECT_EQ(d.fields[1].path, "skipped_stages[0].why");
  EXPECT_FALSE(d.fields[0].within);
  EXPECT_FALSE(d.fields[1].within);
}

TEST(ReportDiff, RulesApplyInOrderFirstMatchWins) {
  json b = report();
  b["time_s"]["rotation"] = 0.26;  // 3.8e-2
  b["time_s"]["total"] = 0.76;     // 1.3e-2
  b["wall_s"] = 9.0;
  const auto rules = parse_tolerance_rules(R"({"time_s.total": 0.02, "time_s.*": 0, "*wall_s": "ignore"})", "t.json");
  ASSERT_EQ(rules.size(), 3u);
  EXPECT_EQ(rules[0].glob, "time_s.total"); // the file's order, not sorted
  const ReportDiff d = diff_json(report(), b, tol(0, rules));
  ASSERT_EQ(d.fields.size(), 2u);
  EXPECT_EQ(d.fields[0].path, "time_s.rotation");
  EXPECT_FALSE(d.fields[0].within);
  EXPECT_EQ(d.fields[1].path, "time_s.total");
  EXPECT_TRUE(d.fields[1].within);
  EXPECT_EQ(d.ignored, 1u);
}

TEST(ReportDiff, RunSpecificFieldsOfReportsAreIgnored) {
  json b = report();
  b["wall_s"] = 12.0;
  Tolerances t = tol(0, report_run_specific_rules());
  EXPECT_TRUE(diff_json(report(), b, t).within_tolerance());
}

TEST(ReportDiff, Globs) {
  EXPECT_TRUE(glob_match("*", ""));
  EXPECT_TRUE(glob_match("*.wall_s", "raycaster.wall_s"));
  EXPECT_FALSE(glob_match("*.wall_s", "wall_s"));
  EXPECT_TRUE(glob_match("a*b*c", "a.x[3].b.c"));
  EXPECT_TRUE(glob_match("skipped_stages[?].why", "skipped_stages[0].why"));
  EXPECT_FALSE(glob_match("skipped_stages[?].why", "skipped_stages[10].why"));
  EXPECT_FALSE(glob_match("time_s", "time_s.total"));
}

TEST(ReportDiff, BadToleranceFilesAreInputErrors) {
  EXPECT_THROW(parse_tolerance_rules("[1, 2]", "t.json"), InputError);
  EXPECT_THROW(parse_tolerance_rules("{\"a\": -1}", "t.json"), InputError);
  EXPECT_THROW(parse_tolerance_rules("{\"a\": \"skip\"}", "t.json"), InputError);
  EXPECT_THROW(parse_tolerance_rules("{\"a\": ", "t.json"), InputError);
  try {
    parse_tolerance_rules("{\"time_s.*\": true}", "t.json");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("t.json: the tolerance of 'time_s.*'"), std::string::npos) << e.what();
  }
}

TEST(ReportDiff, ARuleOnAContainerCoversWhatIsInIt) {
  const Tolerances t = tol(0, {{"rerun", std::nullopt}, {"time_s", 0.5}});
  EXPECT_FALSE(t.for_path("rerun.command_line[3]"));
  EXPECT_FALSE(t.for_path("rerun"));
  EXPECT_EQ(t.for_path("time_s.total"), 0.5);
  EXPECT_EQ(t.for_path("rerunning"), 0.0);
  EXPECT_EQ(t.for_path("time_s_other"), 0.0);
}
