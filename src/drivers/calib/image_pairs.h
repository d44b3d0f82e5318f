// Where the chessboard pictures of a stereo calibration come from: OpenCV's image list file
// (stereo_calib.xml: one sequence of file names, left then right of each pair), a directory of
// left*/right* files, or two shell globs. Thread-safety: reentrant functions, nothing shared.
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

namespace hmc::drivers {

/// Bad calibration input (missing file, unpaired images, no board found...). The message
/// names the file and says what to do.
class CalibrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct ImagePair {
  std::filesystem::path left;
  std::filesystem::path right;
};

/// Reads an OpenCV image list (XML or YAML, first top-level node a sequence of file names,
/// alternating left and right). Relative names are resolved against the list's directory.
std::vector<ImagePair> read_image_list(const std::filesystem::path& list_file);

/// Pairs `left*` with `right*` files of a directory (image extensions only), both sorted by
/// name; throws if the counts differ or the directory has none.
std::vector<ImagePair> pairs_from_directory(const std::filesystem::path& directory);

/// Expands two shell globs and pairs them in sorted order; throws naming the glob that
/// matched nothing or the counts when they differ.
std::vector<ImagePair> pairs_from_globs(const std::string& left_glob,
                                        const std::string& right_glob);

/// Expands one glob, sorted; throws naming the glob when it matches nothing.
std::vector<std::filesystem::path> expand_glob(const std::string& pattern);

}  // namespace hmc::drivers
