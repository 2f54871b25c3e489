#include <gtest/gtest.h>

#include "cli_runner.h"

namespace agrivo::test {
namespace {
const std::string kExample = (sourceDir() / "examples" / "data").string();
}

TEST(Cli, TopLevelHelpListsCommands) {
  const CliResult r = runCli("--help");
  EXPECT_EQ(r.exit_code, 0) << r.err;
  for (const char* cmd : {"eval", "info", "simulate", "odometry", "calibrate"}) EXPECT_NE(r.out.find(cmd), std::string::npos) << cmd;
}

TEST(Cli, EverySubcommandHasHelp) {
  for (const char* cmd : {"eval", "info", "simulate", "odometry", "calibrate"}) {
    const CliResult r = runCli(std::string(cmd) + " --help");
    EXPECT_EQ(r.exit_code, 0) << cmd << ": " << r.err;
    EXPECT_NE(r.out.find("Usage"), std::string::npos) << cmd << ": " << r.out;
  }
}

TEST(Cli, UsageErrorsExitWithTwo) {
  EXPECT_EQ(runCli("").exit_code, 2);
  EXPECT_EQ(runCli("no-such-command").exit_code, 2);
  EXPECT_EQ(runCli("eval --no-such-flag a b").exit_code, 2);
  EXPECT_EQ(runCli("eval").exit_code, 2);  // missing positional arguments
}

TEST(Cli, MissingFileExitsWithOneAndNamesIt) {
  const CliResult r = runCli("eval /nonexistent/gt.tum '" + kExample + "/aisle_est.tum'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("/nonexistent/gt.tum"), std::string::npos) << r.err;
}

TEST(Cli, MalformedTrajectoryNamesFileAndLine) {
  const auto dir = scratchDir("cli_malformed");
  {
    std::ofstream f(dir / "bad.tum");
    f << "# header\n0.0 0 0 0 0 0 0 1\n0.1 0 0 zero 0 0 0 1\n";
  }
  const CliResult r = runCli("eval '" + (dir / "bad.tum").string() + "' '" + kExample + "/aisle_est.tum'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("bad.tum:3"), std::string::npos) << r.err;
}

TEST(Cli, EvalOnBundledExample) {
  const CliResult r = runCli("eval '" + kExample + "/aisle_gt.tum' '" + kExample + "/aisle_est.tum' --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("\"endpoint\""), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("\"position_error_percent\""), std::string::npos) << r.out;
}

TEST(Cli, VersionFlag) {
  const CliResult r = runCli("--version");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("agrivo"), std::string::npos);
}

}  // namespace agrivo::test

namespace agrivo::test {

TEST(CliInfo, SummarisesTheRealEurocFolder) {
  const std::string seq = (sharedData() / "euroc-v101-still").string();
  const CliResult r = runCli("info '" + seq + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("752x480"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("frames       20,"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("stereo"), std::string::npos) << r.out;
  const CliResult j = runCli("info '" + seq + "' --json");
  ASSERT_EQ(j.exit_code, 0) << j.err;
  EXPECT_NE(j.out.find("\"frames\": 20"), std::string::npos) << j.out;
  EXPECT_NE(j.out.find("\"stereo\": true"), std::string::npos) << j.out;
}

TEST(CliInfo, MissingSequenceExitsWithOne) {
  const CliResult r = runCli("info /nonexistent/sequence");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("/nonexistent/sequence"), std::string::npos) << r.err;
}

TEST(CliInfo, NonIncreasingStampsNameFileAndLine) {
  const auto dir = scratchDir("cli_info_stamps");
  std::filesystem::create_directories(dir / "cam0" / "data");
  std::filesystem::copy_file(sharedData() / "euroc-v101-still/mav0/cam0/sensor.yaml", dir / "cam0/sensor.yaml");
  {
    std::ofstream f(dir / "cam0/data.csv");
    f << "#timestamp [ns],filename\n100,a.png\n200,b.png\n150,c.png\n";
  }
  const CliResult r = runCli("info '" + dir.string() + "'");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("data.csv:4"), std::string::npos) << r.err;
}

}  // namespace agrivo::test

namespace agrivo::test {

TEST(CliSimulateExample, PhotoScenarioFileRenders) {
  const auto dir = scratchDir("cli_photo_example");
  const std::string yaml = (sourceDir() / "examples/scenarios/lathe-photo-gravel.yaml").string();
  const CliResult r = runCli("simulate '" + yaml + "' --frames 1 --threads 1 -o '" + dir.string() + "'");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(std::filesystem::exists(dir / "cam0" / "data" / "1700000000000000000.png"));
  EXPECT_TRUE(std::filesystem::exists(dir / "cam1" / "data" / "1700000000000000000.png"));
}

}  // namespace agrivo::test
