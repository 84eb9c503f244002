// The read-only HTTP console of a real binpickd (--http-listen) after real PlanPicks on two plant cells: the
// tokens (401 / 403 / 405, the cookie), /metrics against the calls made, and the pages rendered by headless
// Chromium (Debian's chromium: the DOM after the page's script ran, and a screenshot to look at).
// Own binary (web_e2e_tests, ctest label "web"); one binpickd for the suite.

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <memory>
#include <regex>
#include <sstream>

#include <gtest/gtest.h>

#include "tests/e2e/binpickd_process.h"
#include "tests/e2e/http_get.h"
#include "tests/e2e/plant_fixture.h"

namespace binpick::testing {
namespace {

namespace v1 = binpick::v1;

// What the suite did over gRPC, to compare /metrics with.
struct Plant {
  std::unique_ptr<TempDir> dir;
  std::unique_ptr<BinpickdProcess> server;
  int http_port = 0;
  std::string token_a, token_b;
  v1::PlanPicksResponse belt_reply, bin_reply;
  int list_parts_calls = 0, get_part_not_found_calls = 0, plan_picks_calls = 0, outcome_calls = 0;
  v1::CalibrationDrift drift_a, drift_b;  // the last drift checks of cells a and b
};
Plant* plant = nullptr;

// Cell a's sensor is where its calibration says (OK), cell b's turned by 0.5 deg (ALARM): the overview's verdicts.
absl::Status CheckDrift(Plant* p, const PlantInputs& in) {
  Eigen::Isometry3d X_WS_turned = in.bin.X_WS;
  X_WS_turned.linear() =
      X_WS_turned.linear() * Eigen::AngleAxisd(0.5 * M_PI / 180, Eigen::Vector3d::UnitY()).toRotationMatrix();
  struct Check {
    std::string cell, token;
    const Eigen::Isometry3d* X_WS;
    v1::CalibrationDrift* reply;
  };
  for (const Check& check : {Check{"cells/a", p->token_a, &in.bin.X_WS, &p->drift_a},
                             Check{"cells/b", p->token_b, &X_WS_turned, &p->drift_b}}) {
    client::Client cell = p->server->NewClient(check.token);
    const v1::VerifySensorToWorldRequest request = PlantDriftCheck(check.cell, in, *check.X_WS);
    if (auto s = FromGrpc(cell.calibrations().VerifySensorToWorld(cell.NewContext().get(), request, check.reply),
                          "VerifySensorToWorld");
        !s.ok()) {
      return s;
    }
  }
  if (p->drift_a.alarm() || !p->drift_b.alarm()) return absl::InternalError("drift verdicts not as planted");
  return absl::OkStatus();
}

absl::Status MakePicks(Plant* p) {
  client::Client admin = p->server->NewClient();
  const PlantInputs in = RenderPlantInputs();
  if (absl::Status s = CreatePlantCatalog(admin); !s.ok()) return s;
  absl::StatusOr<std::string> a = CreatePlantCell(admin, in, "a");
  if (!a.ok()) return a.status();
  absl::StatusOr<std::string> b = CreatePlantCell(admin, in, "b");
  if (!b.ok()) return b.status();
  p->token_a = *a;
  p->token_b = *b;
  client::Client cell_a = p->server->NewClient(p->token_a);
  const std::pair<bool, v1::PlanPicksResponse*> picks[] = {{false, nullptr}, {false, &p->belt_reply},
                                                           {true, &p->bin_reply}};
  for (const auto& [three_d, keep] : picks) {
    v1::PlanPicksResponse reply;
    ++p->plan_picks_calls;
    if (auto s = FromGrpc(cell_a.picks().PlanPicks(cell_a.NewContext().get(), PlantPickRequest(in, "cells/a", three_d),
                                                   &reply), "PlanPicks");
        !s.ok()) {
      return s;
    }
    if (keep != nullptr) *keep = reply;
  }
  for (const v1::PlanPicksResponse* reply : {&p->belt_reply, &p->bin_reply}) {
    if (reply->grasps_size() == 0) return absl::InternalError("a plant pick found no grasp");
    v1::ReportPickOutcomeRequest report;
    report.set_cell("cells/a");
    report.set_part(reply->part());
    report.set_grasp_point(reply->grasps(0).grasp_point());
    *report.mutable_x_wt() = reply->grasps(0).x_wt();
    report.set_success(reply == &p->belt_reply);
    report.set_reason(reply == &p->belt_reply ? "" : "dropped");
    v1::ReportPickOutcomeResponse ignored;
    ++p->outcome_calls;
    if (auto s = FromGrpc(cell_a.picks().ReportPickOutcome(cell_a.NewContext().get(), report, &ignored), "Report");
        !s.ok()) {
      return s;
    }
  }
  for (int i = 0; i < 7; ++i, ++p->list_parts_calls) {
    v1::ListPartsResponse parts;
    admin.parts().ListParts(admin.NewContext().get(), v1::ListPartsRequest(), &parts);
  }
  for (int i = 0; i < 4; ++i, ++p->get_part_not_found_calls) {
    v1::GetPartRequest get;
    get.set_name("parts/missing" + std::to_string(i));
    v1::Part part;
    admin.parts().GetPart(admin.NewContext().get(), get, &part);
  }
  return CheckDrift(p, in);
}

class WebConsoleE2E : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    plant = new Plant;
    plant->dir = std::make_unique<TempDir>();
    const std::string port_file = plant->dir->file("http.port");
    plant->server = std::make_unique<BinpickdProcess>(
        plant->dir->file("binpick.db"), std::vector<std::string>{"--http-listen", "127.0.0.1:0", "--http-port-file",
                                                                  port_file, "--record-picks-per-cell", "5"});
    if (!plant->server->ok()) return;
    std::ifstream(port_file) >> plant->http_port;
    setup_status_ = MakePicks(plant);
  }
  static void TearDownTestSuite() {
    delete plant;
    plant = nullptr;
  }
  void SetUp() override {
    ASSERT_TRUE(plant->server->ok()) << plant->server->log();
    ASSERT_GT(plant->http_port, 0);
    ASSERT_TRUE(setup_status_.ok()) << setup_status_ << "\n" << plant->server->log();
  }
  static inline absl::Status setup_status_;
};

// The value of the sample line `series` ("name{labels}") in a scrape; -1 when absent.
double Sample(const std::string& scrape, const std::string& series) {
  std::istringstream lines(scrape);
  for (std::string line; std::getline(lines, line);) {
    if (line.rfind(series + " ", 0) == 0) return std::stod(line.substr(series.size() + 1));
  }
  return -1;
}

// Checks every histogram series of a scrape: buckets non-decreasing, +Inf == _count. Returns the bucket lines seen.
int ExpectHistogramsConsistent(const std::string& m) {
  std::map<std::string, std::pair<double, double>> last_and_inf;  // series without le -> (last bucket, +Inf)
  const std::regex bucket(R"re((\w+)_bucket\{(.*)le="([^"]+)"\} (\S+))re");
  std::istringstream lines(m);
  int buckets = 0;
  for (std::string line; std::getline(lines, line);) {
    std::smatch match;
    if (!std::regex_match(line, match, bucket)) continue;
    ++buckets;
    std::string labels = match[2];
    if (!labels.empty()) labels.pop_back();  // the comma before le
    const std::string key = match[1].str() + "{" + labels + "}";
    const double v = std::stod(match[4]);
    EXPECT_GE(v, last_and_inf[key].first) << line;
    last_and_inf[key].first = v;
    if (match[3] == "+Inf") last_and_inf[key].second = v;
  }
  for (const auto& [key, values] : last_and_inf) {
    const std::string name = key.substr(0, key.find('{'));
    const std::string labels = key.substr(key.find('{'));
    EXPECT_EQ(values.second, Sample(m, name + "_count" + (labels == "{}" ? "" : labels))) << key;
  }
  return buckets;
}

TEST_F(WebConsoleE2E, MetricsCountTheCallsMadeAndHistogramsAreConsistent) {
  ASSERT_EQ(HttpGet(plant->http_port, "/metrics").status, 401);
  ASSERT_EQ(HttpGet(plant->http_port, "/metrics", plant->token_a).status, 403) << "labels name every cell";
  const HttpResponse r = HttpGet(plant->http_port, "/metrics", kAdminToken);
  ASSERT_EQ(r.status, 200);
  EXPECT_EQ(r.Header("Content-Type"), "text/plain; version=0.0.4; charset=utf-8");
  const std::string& m = r.body;
  EXPECT_EQ(Sample(m, R"(binpick_grpc_requests_total{method="PlanPicks",code="OK"})"), plant->plan_picks_calls) << m;
  EXPECT_EQ(Sample(m, R"(binpick_grpc_requests_total{method="ListParts",code="OK"})"), plant->list_parts_calls);
  EXPECT_EQ(Sample(m, R"(binpick_grpc_requests_total{method="GetPart",code="NOT_FOUND"})"),
            plant->get_part_not_found_calls);
  EXPECT_EQ(Sample(m, R"(binpick_grpc_requests_total{method="ReportPickOutcome",code="OK"})"), plant->outcome_calls);
  EXPECT_EQ(Sample(m, R"(binpick_grpc_request_duration_seconds_count{method="PlanPicks",cell="cells/a"})"),
            plant->plan_picks_calls);
  EXPECT_EQ(Sample(m, R"(binpick_plan_picks_detections_count)"), plant->plan_picks_calls);
  EXPECT_EQ(Sample(m, R"(binpick_plan_picks_stage_duration_seconds_count{stage="resolve"})"), plant->plan_picks_calls);
  EXPECT_EQ(Sample(m, R"(binpick_pick_outcomes_total{cell="cells/a",result="success"})"), 1);
  EXPECT_EQ(Sample(m, R"(binpick_pick_outcomes_total{cell="cells/a",result="failure"})"), 1);
  EXPECT_EQ(Sample(m, R"(binpick_grpc_in_flight_requests{method="PlanPicks"})"), 0);
  EXPECT_EQ(Sample(m, R"(binpick_plan_picks_grasps_sum)"),
            plant->belt_reply.grasps_size() * 2 + plant->bin_reply.grasps_size());
  EXPECT_GT(Sample(m, R"(binpick_db_operation_duration_seconds_count{operation="get"})"), 0);
  EXPECT_GE(Sample(m, R"(binpick_derived_cache_lookups_total{cache="detector_2d",result="hit"})"), 1);
  EXPECT_EQ(Sample(m, R"(binpick_derived_cache_lookups_total{cache="detector_2d",result="miss"})"), 1);
  EXPECT_GT(ExpectHistogramsConsistent(m), 50);
}

TEST_F(WebConsoleE2E, TokensDecideWhatIsShownAndOnlyGetIsServed) {
  const int port = plant->http_port;
  HttpResponse r = HttpGet(port, "/");
  EXPECT_EQ(r.status, 401);
  EXPECT_NE(r.body.find("name=\"token\""), std::string::npos) << "the login form";
  EXPECT_EQ(HttpGet(port, "/api/overview").status, 401);
  EXPECT_EQ(HttpGet(port, "/api/overview", "wrong").status, 401);
  EXPECT_EQ(HttpGet(port, "/api/cells/a", plant->token_a).status, 200);
  EXPECT_EQ(HttpGet(port, "/api/cells/b", plant->token_a).status, 403);
  EXPECT_EQ(HttpGet(port, "/cells/b", plant->token_a).status, 403);
  EXPECT_EQ(HttpGet(port, "/api/cells/nope", kAdminToken).status, 404);
  r = HttpGet(port, "/api/overview", plant->token_b);
  ASSERT_EQ(r.status, 200);
  EXPECT_EQ(r.body.find("cells/a"), std::string::npos) << "a cell token sees only its own cell: " << r.body;
  EXPECT_NE(r.body.find("cells/b"), std::string::npos);
  for (const char* method : {"POST", "PUT", "DELETE", "HEAD"}) {
    r = HttpRequest(port, method, "/api/overview", "Authorization: Bearer " + std::string(kAdminToken) + "\r\n");
    EXPECT_EQ(r.status, 405) << method;
  }
  // ?token= sets an HttpOnly cookie and sends the browser on without the token in the address.
  EXPECT_EQ(HttpGet(port, "/?token=wrong").status, 401);
  r = HttpGet(port, "/cells/a?token=" + plant->token_a);
  ASSERT_EQ(r.status, 303);
  EXPECT_EQ(r.Header("Location"), "/cells/a");
  const std::string cookie = r.Header("Set-Cookie");
  EXPECT_NE(cookie.find("HttpOnly"), std::string::npos) << cookie;
  const std::string pair = cookie.substr(0, cookie.find(';'));
  EXPECT_EQ(HttpRequest(port, "GET", "/api/cells/a", "Cookie: " + pair + "\r\n").status, 200);
  EXPECT_EQ(HttpRequest(port, "GET", "/api/cells/b", "Cookie: " + pair + "\r\n").status, 403);
  // Oversized request headers are refused, not read without bound.
  r = HttpRequest(port, "GET", "/", "X-Big: " + std::string(64 * 1024, 'x') + "\r\n");
  EXPECT_TRUE(r.status == 413 || r.status == 431 || r.status == 400 || r.status == 0) << r.status;
  EXPECT_EQ(HttpGet(port, "/api/overview", kAdminToken).status, 200) << "still serving";
}

// Headless Chromium's DOM of `target` after the page's script ran, and a screenshot of it when `png` is set (one
// browser run: Chromium's start dominates, several seconds on a loaded machine).
std::string ChromiumDom(const std::string& target, const std::string& png = "") {
  TempDir profile;
  const std::string url = "http://127.0.0.1:" + std::to_string(plant->http_port) + target;
  const std::string shot = png.empty() ? "" : "--window-size=1400,2400 --screenshot=" + png + " ";
  return RunCommand("chromium --headless --disable-gpu --no-sandbox --no-first-run --user-data-dir=" +
                    profile.path() + " --virtual-time-budget=3000 " + shot + "--dump-dom '" + url + "' 2>/dev/null")
      .out;
}

TEST_F(WebConsoleE2E, ChromiumRendersTheOverviewOfEveryCell) {
  const std::string overview = ChromiumDom("/?token=" + std::string(kAdminToken));
  EXPECT_NE(overview.find("class=\"cell-link\">cells/a</a>"), std::string::npos) << overview;
  EXPECT_NE(overview.find("class=\"cell-link\">cells/b</a>"), std::string::npos);
  EXPECT_NE(overview.find("50.0 % (1/2)"), std::string::npos) << "success rate of the last hour";
  EXPECT_NE(overview.find("SENSOR_TO_WORLD"), std::string::npos) << "calibration age";
  EXPECT_NE(overview.find("RPCs"), std::string::npos) << "server health";
  // The last drift verdict of each cell, in its row: a's sensor where its calibration says, b's turned.
  std::smatch drift_a, drift_b;
  ASSERT_TRUE(std::regex_search(overview, drift_a, std::regex(R"re(cells/a</a>.*?class="ok drift">OK: ([0-9.]+) mm)re")))
      << overview;
  EXPECT_LT(std::stod(drift_a[1]), 0.05);
  ASSERT_TRUE(std::regex_search(overview, drift_b, std::regex(R"re(cells/b</a>.*?class="bad drift">ALARM: ([0-9.]+) mm)re")))
      << overview;
  EXPECT_NEAR(std::stod(drift_b[1]), plant->drift_b.max_displacement_mm(), 0.006);
  EXPECT_GT(std::stod(drift_b[1]), 1.0);
}

TEST_F(WebConsoleE2E, ChromiumRendersACellPageWithPicksOutcomeRejectionsAndPicture) {
  const std::string shot = (std::filesystem::current_path() / "web_console_cell_a.png").string();
  std::filesystem::remove(shot);
  const std::string cell = ChromiumDom("/cells/a?token=" + std::string(kAdminToken), shot);
  EXPECT_NE(cell.find("class=\"debug-picture\""), std::string::npos) << cell;
  EXPECT_NE(cell.find(plant->bin_reply.grasps(0).grasp_point()), std::string::npos);
  EXPECT_NE(cell.find("FAILED (dropped)"), std::string::npos) << "the outcome joined to the 3D pick";
  EXPECT_NE(cell.find("class=\"taken grasp\""), std::string::npos);
  const std::string reason = v1::RejectionReason_Name(plant->bin_reply.rejections(0).reason()).substr(17);
  EXPECT_NE(cell.find(">" + reason + " x "), std::string::npos) << "rejections grouped by reason: " << reason;
  EXPECT_NE(cell.find("id=\"stats-plot\""), std::string::npos) << "the success plot";
  EXPECT_TRUE(std::filesystem::exists(shot));
  std::printf("screenshot of the cell page: %s\n", shot.c_str());
  // The pictures themselves are PNGs served from memory, to the cell's own token only.
  std::smatch src;
  ASSERT_TRUE(std::regex_search(cell, src, std::regex(R"re(src="(/cells/a/picks/\d+\.png)")re")));
  const HttpResponse png = HttpGet(plant->http_port, src[1], kAdminToken);
  ASSERT_EQ(png.status, 200);
  EXPECT_EQ(png.body.substr(1, 3), "PNG");
  EXPECT_EQ(HttpGet(plant->http_port, src[1], plant->token_a).status, 200);
  EXPECT_EQ(HttpGet(plant->http_port, src[1], plant->token_b).status, 403);
}

TEST_F(WebConsoleE2E, ChromiumWithACellTokenCannotOpenAnotherCellsPage) {
  const std::string other = ChromiumDom("/cells/a?token=" + plant->token_b);
  EXPECT_NE(other.find("<h2>403</h2>"), std::string::npos) << other;
  EXPECT_EQ(other.find("debug-picture"), std::string::npos);
  EXPECT_EQ(other.find("edge_"), std::string::npos) << "nothing of cell a";
}


// binpick_grpc_requests_total per (method, code) of a scrape.
std::map<std::pair<std::string, std::string>, double> RequestsByMethodAndCode(const std::string& scrape) {
  std::map<std::pair<std::string, std::string>, double> out;
  const std::regex sample(R"re(binpick_grpc_requests_total\{method="([^"]+)",code="([^"]+)"\} (\S+))re");
  std::istringstream lines(scrape);
  for (std::string line; std::getline(lines, line);) {
    std::smatch match;
    if (std::regex_match(line, match, sample)) out[{match[1], match[2]}] = std::stod(match[3]);
  }
  return out;
}

// binpick_grpc_request_duration_seconds_count per method of a scrape, summed over cells.
std::map<std::string, double> TimedCallsByMethod(const std::string& scrape) {
  std::map<std::string, double> out;
  const std::regex sample(R"re(binpick_grpc_request_duration_seconds_count\{method="([^"]+)",cell="[^"]*"\} (\S+))re");
  std::istringstream lines(scrape);
  for (std::string line; std::getline(lines, line);) {
    std::smatch match;
    if (std::regex_match(line, match, sample)) out[match[1]] += std::stod(match[2]);
  }
  return out;
}

std::string FileText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// binpick-load (tests/bench/load_generator.cc, its own binpickd with the console on) for a few seconds: /metrics
// scraped right before and right after its timed phases grew by exactly the calls it made and printed, per method
// and status code, in the counters and in the latency histograms; nothing else was counted; every histogram stays
// consistent.
TEST(LoadRunMetricsE2E, MetricsGrewByExactlyTheCallsTheLoadGeneratorMade) {
  TempDir dir;
  const std::string scrape = dir.file("metrics.txt");
  const CommandResult run = RunCommand(std::string(BINPICK_LOAD_PATH) +
                                       " --cells 2 --duration-s 3 --warmup-s 0 --rss-every-s 0 --metrics-out " + scrape);
  ASSERT_EQ(run.exit_code, 0) << run.out;
  std::map<std::pair<std::string, std::string>, double> made;  // (method, code) -> calls, as binpick-load printed
  std::map<std::string, double> made_by_method;
  const std::regex printed(R"re(  calls (\w+) (\w+) (\d+))re");
  std::istringstream lines(run.out);
  for (std::string line; std::getline(lines, line);) {
    std::smatch match;
    if (!std::regex_match(line, match, printed)) continue;
    made[{match[1], match[2]}] = std::stod(match[3]);
    made_by_method[match[1]] += std::stod(match[3]);
  }
  ASSERT_GT((made[{"PlanPicks", "OK"}]), 0) << run.out;
  ASSERT_GT((made[{"ListParts", "OK"}]), 0) << run.out;
  ASSERT_GT((made[{"GetCell", "OK"}]), 0) << run.out;
  const std::string before = FileText(scrape + ".before"), after = FileText(scrape);
  ASSERT_NE(after.find("binpick_grpc_requests_total"), std::string::npos) << after;
  std::map<std::pair<std::string, std::string>, double> grown = RequestsByMethodAndCode(after);
  for (const auto& [key, n] : RequestsByMethodAndCode(before)) grown[key] -= n;
  for (const auto& [key, n] : grown) EXPECT_EQ(n, made[key]) << key.first << " " << key.second;
  for (const auto& [key, n] : made) EXPECT_EQ(grown[key], n) << key.first << " " << key.second << " not counted";
  std::map<std::string, double> timed = TimedCallsByMethod(after);
  for (const auto& [method, n] : TimedCallsByMethod(before)) timed[method] -= n;
  for (const auto& [method, n] : timed) EXPECT_EQ(n, made_by_method[method]) << method;
  EXPECT_EQ(Sample(after, R"(binpick_grpc_in_flight_requests{method="PlanPicks"})"), 0);
  EXPECT_GT(ExpectHistogramsConsistent(after), 50);
  EXPECT_GT(ExpectHistogramsConsistent(before), 50);
}

}  // namespace
}  // namespace binpick::testing
