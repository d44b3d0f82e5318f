#include "drivers/calib/image_pairs.h"

#include <glob.h>

#include <algorithm>
#include <opencv2/core.hpp>
#include <set>

namespace hmc::drivers {
namespace fs = std::filesystem;

std::vector<ImagePair> read_image_list(const fs::path& list_file) {
  if (!fs::exists(list_file)) {
    throw CalibrationError("image list " + list_file.string() +
                           " does not exist; give an OpenCV image list such as "
                           "stereo_calib.xml, a directory of left*/right* images, or globs");
  }
  cv::FileStorage storage;
  try {
    storage.open(list_file.string(), cv::FileStorage::READ);
  } catch (const cv::Exception& e) {
    throw CalibrationError("image list " + list_file.string() +
                           " is not OpenCV XML/YAML: " + e.what());
  }
  if (!storage.isOpened()) {
    throw CalibrationError("cannot read image list " + list_file.string() +
                           "; it must be OpenCV XML or YAML (like stereo_calib.xml)");
  }
  const cv::FileNode list = storage.getFirstTopLevelNode();
  if (list.type() != cv::FileNode::SEQ) {
    throw CalibrationError("image list " + list_file.string() +
                           ": the first node must be a sequence of file names");
  }
  std::vector<fs::path> files;
  for (const auto& item : list) {
    if (!item.isString()) {
      throw CalibrationError("image list " + list_file.string() +
                             ": every entry must be a file name string");
    }
    fs::path file = static_cast<std::string>(item);
    if (file.is_relative()) file = list_file.parent_path() / file;
    files.push_back(file);
  }
  if (files.empty() || files.size() % 2 != 0) {
    throw CalibrationError("image list " + list_file.string() + " has " +
                           std::to_string(files.size()) +
                           " names; it needs a non-zero even count (left, right, left, ...)");
  }
  std::vector<ImagePair> pairs;
  for (std::size_t i = 0; i < files.size(); i += 2) pairs.push_back({files[i], files[i + 1]});
  return pairs;
}

namespace {

bool is_image(const fs::path& file) {
  static const std::set<std::string> kExtensions{".png", ".jpg",  ".jpeg", ".bmp",
                                                 ".tif", ".tiff", ".pgm",  ".ppm"};
  std::string ext = file.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return kExtensions.count(ext) > 0;
}

std::vector<ImagePair> zip(const std::vector<fs::path>& left, const std::vector<fs::path>& right,
                           const std::string& what) {
  if (left.size() != right.size()) {
    throw CalibrationError(what + ": " + std::to_string(left.size()) + " left images but " +
                           std::to_string(right.size()) +
                           " right images; every left picture needs its right partner");
  }
  std::vector<ImagePair> pairs;
  for (std::size_t i = 0; i < left.size(); ++i) pairs.push_back({left[i], right[i]});
  return pairs;
}

}  // namespace

std::vector<ImagePair> pairs_from_directory(const fs::path& directory) {
  if (!fs::is_directory(directory)) {
    throw CalibrationError(directory.string() + " is not a directory of left*/right* images");
  }
  std::vector<fs::path> left;
  std::vector<fs::path> right;
  for (const auto& entry : fs::directory_iterator(directory)) {
    if (!entry.is_regular_file() || !is_image(entry.path())) continue;
    const std::string name = entry.path().filename().string();
    if (name.rfind("left", 0) == 0) left.push_back(entry.path());
    if (name.rfind("right", 0) == 0) right.push_back(entry.path());
  }
  std::sort(left.begin(), left.end());
  std::sort(right.begin(), right.end());
  if (left.empty()) {
    throw CalibrationError("directory " + directory.string() +
                           " has no left*/right* images (png, jpg, bmp, tif, pgm)");
  }
  return zip(left, right, "directory " + directory.string());
}

std::vector<fs::path> expand_glob(const std::string& pattern) {
  glob_t matches{};
  const int status = glob(pattern.c_str(), 0, nullptr, &matches);
  std::vector<fs::path> files;
  if (status == 0) {
    for (std::size_t i = 0; i < matches.gl_pathc; ++i) files.emplace_back(matches.gl_pathv[i]);
  }
  globfree(&matches);
  if (files.empty()) {
    throw CalibrationError("glob '" + pattern +
                           "' matches no file; quote it so the shell does not expand it, and "
                           "check the directory");
  }
  std::sort(files.begin(), files.end());
  return files;
}

std::vector<ImagePair> pairs_from_globs(const std::string& left_glob,
                                        const std::string& right_glob) {
  const auto left = expand_glob(left_glob);  // left first, so its error comes first
  const auto right = expand_glob(right_glob);
  return zip(left, right, "globs '" + left_glob + "' and '" + right_glob + "'");
}

}  // namespace hmc::drivers
