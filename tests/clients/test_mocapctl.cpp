// `mocapctl` against the real mocapd: `query --json` must reproduce `mocap sample --json` on the
// same files, and the other commands must run with the documented exit codes.

#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "child_process.hpp"

namespace mocap::test {
namespace {

using Json = nlohmann::ordered_json;  // keeps "tips" in the printed (breadth-first) order

const std::string kMocapctl = MOCAP_MOCAPCTL_PATH;

// Every ',' and ':' outside strings followed by one space: Python's json.dumps separators.
bool has_python_separators(const std::string& text) {
  bool in_string = false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\')
        ++i;
      else if (c == '"')
        in_string = false;
      continue;
    }
    if (c == '"') in_string = true;
    if ((c == ',' || c == ':') && (i + 1 >= text.size() || text[i + 1] != ' ')) return false;
  }
  return true;
}

void expect_same_samples(const Json& actual, const Json& expected, double tolerance) {
  ASSERT_EQ(actual["bones"], expected["bones"]);
  ASSERT_EQ(actual["samples"].size(), expected["samples"].size());
  for (std::size_t s = 0; s < expected["samples"].size(); ++s) {
    const Json& a = actual["samples"][s];
    const Json& e = expected["samples"][s];
    EXPECT_EQ(a["time"].get<double>(), e["time"].get<double>());
    for (std::size_t k = 0; k < 3; ++k)
      EXPECT_NEAR(a["root"][k].get<double>(), e["root"][k].get<double>(), tolerance) << "root";
    ASSERT_EQ(a["tips"].size(), e["tips"].size());
    auto a_tip = a["tips"].begin();
    for (auto e_tip = e["tips"].begin(); e_tip != e["tips"].end(); ++e_tip, ++a_tip) {
      ASSERT_EQ(a_tip.key(), e_tip.key()) << "tips order differs at sample " << s;
      for (std::size_t k = 0; k < 3; ++k)
        EXPECT_NEAR((*a_tip)[k].get<double>(), (*e_tip)[k].get<double>(), tolerance)
            << e_tip.key() << " at time " << e["time"];
    }
  }
}

class MocapctlLive : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
#if defined(MOCAP_MOCAPD_PATH) && defined(MOCAP_MOCAP_PATH)
    data_dir_ = make_temp_dir("mocapctl-synth-");
    const CommandResult synth =
        run_command({MOCAP_MOCAP_PATH, "synth", "--out", data_dir_.string(), "--kind", "run"});
    if (synth.exit_code != 0) throw std::runtime_error("mocap synth failed: " + synth.err);
    daemon_ = std::make_unique<Daemon>(
        MOCAP_MOCAPD_PATH, std::vector<std::string>{"--clip", "demo=" + asf() + ":" + amc()});
#endif
  }
  static void TearDownTestSuite() {
    daemon_.reset();
    if (!data_dir_.empty()) std::filesystem::remove_all(data_dir_);
  }
  void SetUp() override {
    if (!daemon_) GTEST_SKIP() << "mocapd or mocap was not built: no live mocapctl tests";
  }

  static std::string asf() { return (data_dir_ / "synth.asf").string(); }
  static std::string amc() { return (data_dir_ / "synth_run.amc").string(); }
  static CommandResult ctl(std::vector<std::string> args) {
    args.insert(args.begin(), {kMocapctl, "--server", daemon_->address()});
    return run_command(args);
  }

  static std::filesystem::path data_dir_;
  static std::unique_ptr<Daemon> daemon_;
};

std::filesystem::path MocapctlLive::data_dir_;
std::unique_ptr<Daemon> MocapctlLive::daemon_;

TEST_F(MocapctlLive, QueryJsonMatchesMocapSample) {
#ifdef MOCAP_MOCAP_PATH
  const std::string times = "0,0.1,0.25,0.5,1.234,2";
  const CommandResult ours = ctl({"query", "demo", "--mode", "raw", "--times", times, "--json"});
  ASSERT_EQ(ours.exit_code, 0) << ours.err;
  const CommandResult reference = run_command(
      {MOCAP_MOCAP_PATH, "sample", asf(), amc(), "--mode", "raw", "--times", times, "--json"});
  ASSERT_EQ(reference.exit_code, 0) << reference.err;
  EXPECT_TRUE(has_python_separators(ours.out)) << ours.out.substr(0, 200);
  ASSERT_EQ(ours.out.back(), '\n');
  expect_same_samples(Json::parse(ours.out), Json::parse(reference.out), 1e-6);
#endif
}

// Fit mode: mocapd and `mocap sample` both evaluate world poses with FittedWorldJob (float
// lanes) on the same fit (mocapd's default tolerance 0.01), so they agree to 1e-6 too.
TEST_F(MocapctlLive, FitQueryJsonMatchesMocapSample) {
#ifdef MOCAP_MOCAP_PATH
  const std::string times = "0,0.0123,0.25,0.5,1.234,2";
  const CommandResult ours = ctl({"query", "demo", "--mode", "fit", "--times", times, "--json"});
  ASSERT_EQ(ours.exit_code, 0) << ours.err;
  const CommandResult reference =
      run_command({MOCAP_MOCAP_PATH, "sample", asf(), amc(), "--mode", "fit", "--tolerance", "0.01",
                   "--times", times, "--json"});
  ASSERT_EQ(reference.exit_code, 0) << reference.err;
  expect_same_samples(Json::parse(ours.out), Json::parse(reference.out), 1e-6);
#endif
}

TEST_F(MocapctlLive, QueryTextAndBoneSubset) {
  const CommandResult result = ctl({"query", "demo", "--mode", "raw", "--times", "0.5", "--kind",
                                    "dof_values", "--bones", "root,lfemur"});
  ASSERT_EQ(result.exit_code, 0) << result.err;
  EXPECT_NE(result.out.find("time 0.5"), std::string::npos) << result.out;
  EXPECT_NE(result.out.find("  root "), std::string::npos) << result.out;
  EXPECT_NE(result.out.find("  lfemur "), std::string::npos) << result.out;
}

TEST_F(MocapctlLive, ExitStatusTwoForServerErrorsAndBadInput) {
  const CommandResult unknown = ctl({"query", "jog", "--times", "0"});
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_NE(unknown.err.find("unknown_clip"), std::string::npos) << unknown.err;
  EXPECT_NE(unknown.err.find("jog"), std::string::npos) << unknown.err;

  const CommandResult bad_times = ctl({"query", "demo", "--times", "0,x"});
  EXPECT_EQ(bad_times.exit_code, 2);
  EXPECT_NE(bad_times.err.find("--times: item 2 'x'"), std::string::npos) << bad_times.err;

  const CommandResult bad_bone = ctl({"query", "demo", "--times", "0", "--bones", "tail"});
  EXPECT_EQ(bad_bone.exit_code, 2);
  EXPECT_NE(bad_bone.err.find("'tail'"), std::string::npos) << bad_bone.err;

  EXPECT_EQ(ctl({"query", "demo", "--times", "0", "--json", "--kind", "dof_values"}).exit_code, 2);
  EXPECT_EQ(ctl({"frobnicate"}).exit_code, 2);
}

TEST_F(MocapctlLive, ListSkeletonTimeStats) {
  const CommandResult list = ctl({"list"});
  ASSERT_EQ(list.exit_code, 0) << list.err;
  EXPECT_EQ(list.out.rfind("demo  ", 0), 0u) << list.out;
  const CommandResult list_json = ctl({"list", "--json"});
  ASSERT_EQ(list_json.exit_code, 0) << list_json.err;
  const Json demo = Json::parse(list_json.out)[0];
  EXPECT_EQ(demo["name"], "demo");
  // The loop's source window (SPEC.md 5.5), in both forms.
  ASSERT_TRUE(demo["has_loop"].get<bool>()) << list_json.out;
  const auto first = demo["loop_first_frame"].get<std::uint32_t>();
  const auto last = demo["loop_last_frame"].get<std::uint32_t>();
  EXPECT_LT(first, last);
  EXPECT_LT(last, demo["frame_count"].get<std::uint32_t>());
  EXPECT_EQ(demo["loop_transition_s"].get<double>(), 0.0);
  EXPECT_NE(list.out.find(", frames " + std::to_string(first) + ".." + std::to_string(last)),
            std::string::npos)
      << list.out;

  const CommandResult skeleton = ctl({"skeleton", "demo"});
  ASSERT_EQ(skeleton.exit_code, 0) << skeleton.err;
  EXPECT_NE(skeleton.out.find("bones 31"), std::string::npos) << skeleton.out;
  EXPECT_NE(skeleton.out.find("lfemur parent lhipjoint"), std::string::npos) << skeleton.out;

  const CommandResult time = ctl({"time", "--samples", "4"});
  ASSERT_EQ(time.exit_code, 0) << time.err;
  EXPECT_NE(time.out.find("minimum-delay sample of 4"), std::string::npos) << time.out;

  const CommandResult stats = ctl({"stats", "--json"});
  ASSERT_EQ(stats.exit_code, 0) << stats.err;
  EXPECT_TRUE(Json::parse(stats.out).is_object());
}

TEST_F(MocapctlLive, StreamPrintsIncreasingSequences) {
  const CommandResult stream = ctl({"stream", "demo", "--rate", "100", "--seconds", "0.5", "--mode",
                                    "raw", "--repeat", "--bones", "root"});
  ASSERT_EQ(stream.exit_code, 0) << stream.err;
  std::istringstream lines(stream.out);
  std::string line;
  long previous = -1;
  int frames = 0;
  while (std::getline(lines, line)) {
    if (line.rfind("seq ", 0) != 0) continue;
    const long sequence = std::stol(line.substr(4));
    EXPECT_GT(sequence, previous) << line;
    EXPECT_NE(line.find(" dropped "), std::string::npos) << line;
    previous = sequence;
    ++frames;
  }
  EXPECT_GE(frames, 20) << stream.out;
  EXPECT_NE(stream.out.find("unsubscribed: received"), std::string::npos) << stream.out;
}

TEST_F(MocapctlLive, BenchReportsThroughputAndPercentiles) {
  const CommandResult bench =
      ctl({"bench", "--connections", "2", "--pipeline", "4", "--seconds", "0.5"});
  ASSERT_EQ(bench.exit_code, 0) << bench.err;
  for (const char* field : {"queries ", "poses ", "p50 ", "p90 ", "p99 ", "p999 "})
    EXPECT_NE(bench.out.find(field), std::string::npos) << field << " in " << bench.out;
}

// `rig select` (RIG_PLAYBACK) and `rig status` on mocapd's demo clip with a simulated servo.
TEST(MocapctlRig, SelectShowsInStatusAndErrorsExitTwo) {
#ifdef MOCAP_MOCAPD_PATH
  // The simulated rig the tests share (tests/fixtures/sim_rig.toml).
  Daemon daemon(MOCAP_MOCAPD_PATH, {"--rig", MOCAP_SIM_RIG_PATH});
  const auto ctl = [&](std::vector<std::string> args) {
    args.insert(args.begin(), {kMocapctl, "--server", daemon.address(), "rig"});
    return run_command(args);
  };
  const CommandResult selected =
      ctl({"select", "--clip", "demo", "--mode", "fit", "--speed", "0.5", "--once"});
  ASSERT_EQ(selected.exit_code, 0) << selected.err;
  EXPECT_EQ(selected.out, "rig select: disarmed\n");
  const CommandResult status = ctl({"status"});
  ASSERT_EQ(status.exit_code, 0) << status.err;
  EXPECT_NE(status.out.find("rig.mode fit\n"), std::string::npos) << status.out;
  EXPECT_NE(status.out.find("rig.speed 0.5\n"), std::string::npos) << status.out;
  EXPECT_NE(status.out.find("rig.loop 0\n"), std::string::npos) << status.out;
  const CommandResult unknown = ctl({"select", "--clip", "jog"});
  EXPECT_EQ(unknown.exit_code, 2);
  EXPECT_NE(unknown.err.find("RIG_PLAYBACK.clip"), std::string::npos) << unknown.err;
  EXPECT_EQ(ctl({"select"}).exit_code, 2);                                      // no --clip
  EXPECT_EQ(ctl({"select", "--clip", "demo", "--mode", "slow"}).exit_code, 2);  // bad mode
#else
  GTEST_SKIP() << "mocapd was not built";
#endif
}

TEST(Mocapctl, ConnectionFailureExitsOne) {
  const CommandResult result =
      run_command({kMocapctl, "--server", "unix:/nonexistent/mocapd.sock", "list"});
  EXPECT_EQ(result.exit_code, 1);
  EXPECT_NE(result.err.find("cannot connect to unix:/nonexistent/mocapd.sock"), std::string::npos)
      << result.err;
}

TEST(Mocapctl, HelpAndBadAddress) {
  EXPECT_EQ(run_command({kMocapctl, "--help"}).exit_code, 0);
  const CommandResult query_help = run_command({kMocapctl, "query", "--help"});
  EXPECT_EQ(query_help.exit_code, 0);
  EXPECT_NE(query_help.out.find("--times"), std::string::npos);
  const CommandResult bad = run_command({kMocapctl, "--server", "localhost", "list"});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("missing ':port'"), std::string::npos) << bad.err;
}

}  // namespace
}  // namespace mocap::test
