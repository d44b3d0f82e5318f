// The poses.jsonl reader (pipeline/eval/pose_reader.h): what the tracker writes reads back,
// and a damaged file is refused naming its file, line and field.
#include "pipeline/eval/pose_reader.h"

#include <fmt/format.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>

#include "../common/temp_dir.h"
#include "pipeline/tracker/pose_output.h"

namespace hmc::pipeline {
namespace {

namespace fs = std::filesystem;

/// The line pose_output.h writes for `r`.
std::string line_of(const PoseRecord& r) {
  fmt::memory_buffer out;
  format_pose_json(r, out);
  return fmt::to_string(out);
}

PoseRecord record(uint64_t seq, pf::TrackStatus status) {
  PoseRecord r;
  r.seq = seq;
  r.t_device_ns = 1'000'000 * static_cast<int64_t>(seq);
  r.status = status;
  for (int i = 0; i < model::kStateDim; ++i) r.state[i] = 0.25 * i + static_cast<double>(seq);
  for (int j = 0; j < model::kJointCount; ++j) r.joints[j] = Eigen::Vector3d(j, -0.5 * j, 2.0);
  return r;
}

class PoseReaderTest : public testing::Test {
 protected:
  fs::path write(const std::string& text) {
    const fs::path file = tmp_.path() / "poses.jsonl";
    std::ofstream(file) << text;
    return file;
  }

  /// The message read_poses throws for `text` (empty if it reads).
  std::string error_of(const std::string& text, const PoseFields& required = {}) {
    try {
      read_poses(write(text), required);
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return {};
  }

  test_support::TempDir tmp_{"hmc_pose_reader_"};
};

TEST_F(PoseReaderTest, ReadsWhatTheTrackerWrites) {
  PoseRecord lost = record(8, pf::TrackStatus::kLost);
  lost.joints[2].x() = std::numeric_limits<double>::quiet_NaN();  // written as null
  const fs::path file =
      write(line_of(record(7, pf::TrackStatus::kTracking)) + "\n\n" + line_of(lost) + "\n" +
            line_of(record(9, pf::TrackStatus::kSearching)) + "\n");
  const std::vector<PoseLine> poses = read_poses(file);
  ASSERT_EQ(poses.size(), 3u);
  EXPECT_EQ(poses[0].line, 1);
  EXPECT_EQ(poses[1].line, 3);  // the blank line is skipped, not renumbered
  EXPECT_EQ(poses[0].seq, 7u);
  EXPECT_EQ(poses[0].t_device_ns, 7'000'000);
  EXPECT_EQ(poses[0].status, pf::TrackStatus::kTracking);
  EXPECT_EQ(poses[1].status, pf::TrackStatus::kLost);
  EXPECT_EQ(poses[2].status, pf::TrackStatus::kSearching);
  EXPECT_DOUBLE_EQ(poses[0].state[13], 0.25 * 13 + 7);
  EXPECT_DOUBLE_EQ(poses[0].joints[5].y(), -2.5);
  EXPECT_TRUE(std::isnan(poses[1].joints[2].x()));
  EXPECT_DOUBLE_EQ(poses[1].joints[2].z(), 2.0);
}

TEST_F(PoseReaderTest, ATruncatedLineIsRefusedNamingFileAndLine) {
  const std::string good = line_of(record(1, pf::TrackStatus::kTracking));
  const std::string message = error_of(good + "\n" + good.substr(0, good.size() / 2) + "\n");
  EXPECT_NE(message.find("poses.jsonl:2: not a JSON object"), std::string::npos) << message;
}

TEST_F(PoseReaderTest, ABadFieldIsRefusedNamingIt) {
  const std::string good = line_of(record(1, pf::TrackStatus::kTracking));
  const auto with = [&](const std::string& from, const std::string& to) {
    std::string s = good;
    const std::size_t at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    return "\n" + s.replace(at, from.size(), to) + "\n";
  };
  EXPECT_NE(error_of(with("\"status\":\"tracking\"", "\"status\":\"locked\""))
                .find("poses.jsonl:2: \"status\": 'locked' is not allowed; use one of: searching, "
                      "tracking, lost"),
            std::string::npos);
  EXPECT_NE(error_of(with("\"state\":[", "\"state\":[1,")).find(":2: \"state\" is not an array"),
            std::string::npos);
  EXPECT_NE(error_of(with("\"seq\":1", "\"seq\":\"1\"")).find(":2: \"seq\" is not a number"),
            std::string::npos);
  EXPECT_NE(error_of(with("\"head\":[", "\"head\":[\"x\",")).find(":2: \"joints\".head is not"),
            std::string::npos);
  EXPECT_NE(error_of(with("\"wrist_l\"", "\"wrist_left\"")).find(":2: no \"joints\".wrist_l"),
            std::string::npos);
  EXPECT_NE(error_of("{\"seq\":1}\n").find(":1: no \"t_device_ns\""), std::string::npos);
  EXPECT_NE(error_of("[1,2,3]\n").find(":1: not a JSON object"), std::string::npos);
  EXPECT_TRUE(read_poses(write("")).empty());  // an empty file is no poses, not an error
  EXPECT_THROW(read_poses(tmp_.path() / "none.jsonl"), std::runtime_error);
}

TEST_F(PoseReaderTest, OptionalFieldsKeepTheirDefaults) {
  PoseFields state_only;
  state_only.t_device_ns = state_only.status = state_only.joints = false;
  const std::vector<PoseLine> poses =
      read_poses(write("{\"seq\":4,\"state\":[1,1,1,1,1,1,1,1,1,1,1,1,1,null]}\n"), state_only);
  ASSERT_EQ(poses.size(), 1u);
  EXPECT_EQ(poses[0].status, pf::TrackStatus::kSearching);
  EXPECT_EQ(poses[0].t_device_ns, 0);
  EXPECT_TRUE(std::isnan(poses[0].state[13]));
  // Present fields are checked even when not required.
  EXPECT_NE(error_of("{\"seq\":4,\"state\":[1]}\n", state_only)
                .find(":1: \"state\" is not an array of 14 numbers"),
            std::string::npos);
}

}  // namespace
}  // namespace hmc::pipeline
