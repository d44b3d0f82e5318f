// hmc-calib: chessboard calibration of the stereo head into rig.yaml (DESIGN.md).
//
//   hmc-calib --left 'cal/left*.png' --right 'cal/right*.png' --board 9x6 --square 0.025
//             --out rig.yaml [--mode joint|per_camera] [--rectified check.png]
//   hmc-calib --list stereo_calib.xml --board 9x6 --square 0.025 --out rig.yaml
//   hmc-calib --dir cal/ ...                      (left*/right* files of a directory)
//   hmc-calib --left 'cal/left*.png' --intrinsics-only --out left.yaml   (one camera)
//   hmc-calib --from-ros left.yaml right.yaml --out rig.yaml   (from ROS camera_info files)
//
// A stereo calibration also writes ROS's camera_info files beside rig.yaml
// (left_camera_info.yaml, right_camera_info.yaml; model/ros_camera_info.h).
#include <fmt/core.h>
#include <yaml-cpp/yaml.h>

#include <CLI/CLI.hpp>
#include <cstdio>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <regex>

#include "cli.h"
#include "core/config.h"
#include "drivers/calib/stereo_calibrator.h"
#include "model/calibration.h"
#include "model/ros_camera_info.h"

namespace {

using hmc::drivers::CalibConfig;
using hmc::drivers::CalibrationError;
using hmc::drivers::ImagePair;

void print_pairs(const hmc::drivers::StereoCalibrationResult& result) {
  fmt::print("{:>3}  {:<24} {:<24} {:>8} {:>8} {:>9}  {}\n", "#", "left", "right", "rms L px",
             "rms R px", "epipol px", "status");
  for (std::size_t i = 0; i < result.pairs.size(); ++i) {
    const auto& p = result.pairs[i];
    std::string status = p.used ? "ok" : p.problem;
    if (p.outlier) status = p.used ? "OUTLIER" : "OUTLIER, dropped";
    if (p.used) {
      fmt::print("{:>3}  {:<24} {:<24} {:>8.3f} {:>8.3f} {:>9.3f}  {}\n", i,
                 p.files.left.filename().string(), p.files.right.filename().string(), p.rms_left_px,
                 p.rms_right_px, p.epipolar_px, status);
    } else {
      fmt::print("{:>3}  {:<24} {:<24} {:>8} {:>8} {:>9}  {}\n", i,
                 p.files.left.filename().string(), p.files.right.filename().string(), "-", "-", "-",
                 status);
    }
  }
}

void print_camera(const std::string& name, const hmc::model::CameraCalibration& c) {
  fmt::print("{}: {}x{}  fx {:.2f} fy {:.2f} cx {:.2f} cy {:.2f}  D [", name, c.width, c.height,
             c.K(0, 0), c.K(1, 1), c.K(0, 2), c.K(1, 2));
  for (std::size_t i = 0; i < c.D.size(); ++i) fmt::print("{}{:.5f}", i ? ", " : "", c.D[i]);
  fmt::print("]\n");
}

YAML::Node camera_node(const hmc::model::CameraCalibration& c) {
  YAML::Node n;
  n["width"] = c.width;
  n["height"] = c.height;
  std::vector<double> K(9);
  // Eigen is column-major; rig.yaml is row-major.
  for (int r = 0; r < 3; ++r) {
    for (int col = 0; col < 3; ++col) K[static_cast<std::size_t>(r * 3 + col)] = c.K(r, col);
  }
  n["K"] = K;
  n["K"].SetStyle(YAML::EmitterStyle::Flow);
  n["D"] = c.D;
  n["D"].SetStyle(YAML::EmitterStyle::Flow);
  return n;
}

int run_intrinsics(const std::vector<std::pair<std::string, std::string>>& sides,
                   const CalibConfig& config, const std::string& out) {
  YAML::Node root;
  for (const auto& [name, glob] : sides) {
    const auto result = hmc::drivers::calibrate_camera(hmc::drivers::expand_glob(glob), config);
    fmt::print("{} camera, {} pictures:\n", name, result.images.size());
    for (const auto& image : result.images) {
      if (image.used) {
        fmt::print("  {:<28} rms {:.3f} px{}\n", image.file.filename().string(), image.rms_px,
                   image.outlier ? "  OUTLIER" : "");
      } else {
        fmt::print("  {:<28} {}\n", image.file.filename().string(), image.problem);
      }
    }
    fmt::print("  RMS reprojection error {:.4f} px\n", result.rms_px);
    print_camera("  " + name, result.camera);
    root[name] = camera_node(result.camera);
  }
  std::ofstream file(out);
  if (!file) throw CalibrationError("cannot write " + out + "; check the directory exists");
  file << root << "\n";
  fmt::print("wrote {}\n", out);
  return 0;
}

/// ROS's camera_info pair of `rig`, beside `rig_yaml`, so ROS nodes can use the same calibration.
void write_ros_camera_info(const hmc::model::StereoCalibration& rig,
                           const std::filesystem::path& rig_yaml) {
  const auto ros = hmc::model::ros_camera_info_from_rig(rig);
  const auto dir = rig_yaml.parent_path();
  for (const auto& [info, name] :
       {std::pair{&ros.left, "left_camera_info.yaml"}, {&ros.right, "right_camera_info.yaml"}}) {
    hmc::model::save_ros_camera_info(*info, dir / name);
    fmt::print("wrote {} (ROS camera_info)\n", (dir / name).string());
  }
}

int run_from_ros(const std::vector<std::string>& files, const std::string& out) {
  const auto left = hmc::model::load_ros_camera_info(files[0]);
  const auto right = hmc::model::load_ros_camera_info(files[1]);
  const auto rig = hmc::model::rig_from_ros_camera_info(left, right);
  print_camera("left", rig.left);
  print_camera("right", rig.right);
  fmt::print("T [{:.5f}, {:.5f}, {:.5f}], baseline {:.5f} (the unit of the ROS calibration)\n",
             rig.T.x(), rig.T.y(), rig.T.z(), rig.baseline());
  hmc::model::save_stereo_calibration(rig, out);
  fmt::print("wrote {}\n", out);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Chessboard calibration of the stereo head into rig.yaml"};
  std::string list_file, directory, left_glob, right_glob, board, out, config_file, rectified;
  std::string mode;
  double square_m = 0.0;
  bool drop_outliers = false;
  bool intrinsics_only = false;
  int rectified_pair = 0;
  std::vector<std::string> sets;
  std::vector<std::string> from_ros;
  auto* list_opt = app.add_option("--list", list_file, "OpenCV image list (stereo_calib.xml)");
  auto* dir_opt = app.add_option("--dir", directory, "directory of left*/right* pictures");
  auto* left_opt = app.add_option("--left", left_glob, "glob of left pictures (quote it)");
  app.add_option("--right", right_glob, "glob of right pictures (quote it)");
  app.add_option("--board", board, "inner corners, COLSxROWS, e.g. 9x6");
  app.add_option("--square", square_m, "side of one square, m")
      ->check(hmc::cli::number(1e-4, 10.0));
  app.add_option("--out", out, "rig.yaml to write")->required();
  app.add_option("--mode", mode, "joint (OpenCV stereo_calib flags) or per_camera");
  app.add_flag("--drop-outliers", drop_outliers, "calibrate again without outlier pairs");
  app.add_flag("--intrinsics-only", intrinsics_only,
               "calibrate each given camera on its own; write left:/right: intrinsics");
  app.add_option("--rectified", rectified, "write a rectified side-by-side PNG of one pair");
  app.add_option("--rectified-pair", rectified_pair, "which pair --rectified shows (index)")
      ->check(hmc::cli::integer(0));
  app.add_option("--config", config_file, "calibration config YAML (drivers/calib/calib_config.h)");
  app.add_option("--set", sets, "override a config key, key=value");
  auto* ros_opt = app.add_option("--from-ros", from_ros,
                                 "build rig.yaml from ROS camera_info files: LEFT.yaml RIGHT.yaml")
                      ->expected(2);
  list_opt->excludes(dir_opt, left_opt, ros_opt);
  dir_opt->excludes(left_opt, ros_opt);
  left_opt->excludes(ros_opt);
  hmc::cli::exit_codes(app, {{0, "done"},
                             {1, "failure (pictures that cannot be read or calibrated)"},
                             {2, "bad command line or config"}});
  if (const auto rc = hmc::cli::parse(app, argc, argv)) return *rc;

  try {
    if (!from_ros.empty()) return run_from_ros(from_ros, out);
    if (!board.empty()) {
      std::smatch m;
      if (!std::regex_match(board, m, std::regex(R"((\d+)[xX](\d+))"))) {
        throw CalibrationError("--board '" + board + "' must be COLSxROWS inner corners, e.g. 9x6");
      }
      sets.push_back("board_cols=" + m[1].str());
      sets.push_back("board_rows=" + m[2].str());
    }
    // Given at all, not non-zero: --square 0 must not mean "the config's 0.025 m".
    if (app.count("--square") > 0) sets.push_back(fmt::format("square_m={}", square_m));
    if (!mode.empty()) sets.push_back("mode=" + mode);
    if (drop_outliers) sets.push_back("drop_outliers=true");
    const auto config = hmc::config::load<CalibConfig>(config_file, sets);

    if (intrinsics_only || (!left_glob.empty() && right_glob.empty())) {
      if (left_glob.empty()) throw CalibrationError("--intrinsics-only needs --left (and --right)");
      std::vector<std::pair<std::string, std::string>> sides{{"left", left_glob}};
      if (!right_glob.empty()) sides.emplace_back("right", right_glob);
      return run_intrinsics(sides, config, out);
    }

    std::vector<ImagePair> pairs;
    if (!list_file.empty()) {
      pairs = hmc::drivers::read_image_list(list_file);
    } else if (!directory.empty()) {
      pairs = hmc::drivers::pairs_from_directory(directory);
    } else if (!left_glob.empty()) {
      pairs = hmc::drivers::pairs_from_globs(left_glob, right_glob);
    } else {
      throw CalibrationError("no pictures: give --list FILE, --dir DIR or --left/--right GLOBs");
    }
    fmt::print("{} pairs, board {}x{} inner corners, square {} m, mode {}\n", pairs.size(),
               config.board_cols, config.board_rows, config.square_m,
               hmc::config::enum_name(config.mode, hmc::drivers::kCalibModeNames));
    const auto result = hmc::drivers::calibrate_stereo(pairs, config);
    print_pairs(result);
    fmt::print("pairs used {} of {}\n", result.pairs_used(), result.pairs.size());
    fmt::print("RMS reprojection error {:.4f} px\n", result.rms_px);
    fmt::print("average epipolar error {:.4f} px\n", result.epipolar_px);
    fmt::print("rectified row error {:.4f} px\n", result.rectified_row_error_px);
    print_camera("left", result.rig.left);
    print_camera("right", result.rig.right);
    const auto& T = result.rig.T;
    fmt::print("T [{:.5f}, {:.5f}, {:.5f}] m, baseline {:.5f} m ({:.4f} squares)\n", T.x(), T.y(),
               T.z(), result.rig.baseline(), result.rig.baseline() / config.square_m);
    std::fflush(stdout);
    for (const auto& p : result.pairs) {
      if (p.outlier) {
        fmt::print(stderr, "warning: outlier pair {} / {}: retake it or use --drop-outliers\n",
                   p.files.left.string(), p.files.right.string());
      }
    }
    hmc::model::save_stereo_calibration(result.rig, out);
    fmt::print("wrote {}\n", out);
    write_ros_camera_info(result.rig, out);
    if (!rectified.empty()) {
      if (rectified_pair < 0 || rectified_pair >= static_cast<int>(pairs.size())) {
        throw CalibrationError(
            fmt::format("--rectified-pair {} is not in 0..{}", rectified_pair, pairs.size() - 1));
      }
      const cv::Mat picture = hmc::drivers::rectified_side_by_side(
          result, pairs[static_cast<std::size_t>(rectified_pair)]);
      if (!cv::imwrite(rectified, picture)) {
        throw CalibrationError("cannot write " + rectified +
                               "; use a .png name in a writable "
                               "directory");
      }
      fmt::print("wrote {}\n", rectified);
    }
    return 0;
  } catch (const hmc::config::ConfigError& e) {
    fmt::print(stderr, "hmc-calib: bad config: {}\n", e.what());
    return hmc::cli::kExitUsage;
  } catch (const std::exception& e) {
    fmt::print(stderr, "hmc-calib: {}\n", e.what());
    return hmc::cli::kExitRuntime;
  }
}
