// hmc-learn-skin: writes a skin colour model (config/skin/*.yaml) for the sd and 3d cues,
// either learnt from images with skin masks or from the published skin locus of Soriano et al.
//
//   hmc-learn-skin --images a.png b.png --masks a_mask.png b_mask.png --out skin.yaml
//   hmc-learn-skin --locus soriano --out config/skin/default.yaml
#include <CLI/CLI.hpp>
#include <exception>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "cli.h"
#include "cues/skin/skin_model.h"

int main(int argc, char** argv) {
  CLI::App app{"Learn the skin colour model of the sd and 3d cues"};
  std::vector<std::string> images;
  std::vector<std::string> masks;
  std::string locus;
  std::string out;
  int bins = 32;
  int min_sum = 60;
  double pseudo_count = 1.0;
  app.add_option("--images", images, "BGR images (any format OpenCV reads)");
  app.add_option("--masks", masks, "masks, one per image, non-zero on skin");
  app.add_option("--locus", locus, "build from a published model instead: soriano")
      ->check(CLI::IsMember({"soriano"}));
  app.add_option("--out", out, "output YAML file")->required();
  app.add_option("--bins", bins, "bins per chromaticity axis")->check(hmc::cli::integer(2, 256));
  app.add_option("--min-sum", min_sum, "R+G+B below which a pixel is too dark")
      ->check(hmc::cli::integer(0, 765));
  app.add_option("--pseudo-count", pseudo_count, "per-bin pseudo-count of the non-skin histogram")
      ->check(hmc::cli::number(1e-9, 1e9));
  hmc::cli::exit_codes(app, {{0, "done"},
                             {1, "failure (an image or mask that cannot be read, bad options)"},
                             {2, "bad command line"}});
  if (const auto rc = hmc::cli::parse(app, argc, argv)) return *rc;

  try {
    if (!locus.empty()) {
      if (!images.empty()) throw std::invalid_argument("give either --locus or --images, not both");
      hmc::cues::SkinModel::soriano_locus(bins, min_sum).save(out);
      std::cout << "hmc-learn-skin: wrote the Soriano skin locus model to " << out << "\n";
      return 0;
    }
    if (images.empty() || images.size() != masks.size()) {
      throw std::invalid_argument(
          "give --images and as many --masks (one mask per image), or "
          "--locus soriano");
    }
    hmc::cues::SkinLearner learner(bins, min_sum);
    for (std::size_t i = 0; i < images.size(); ++i) {
      const cv::Mat image = cv::imread(images[i], cv::IMREAD_COLOR);
      const cv::Mat mask = cv::imread(masks[i], cv::IMREAD_GRAYSCALE);
      if (image.empty()) throw std::runtime_error("cannot read image '" + images[i] + "'");
      if (mask.empty()) throw std::runtime_error("cannot read mask '" + masks[i] + "'");
      try {
        learner.add(image, mask);
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument("mask '" + masks[i] + "' for image '" + images[i] +
                                    "': " + e.what());
      }
    }
    learner
        .finish(
            "learnt by hmc-learn-skin from " + std::to_string(images.size()) + " images with masks",
            pseudo_count)
        .save(out);
    std::cout << "hmc-learn-skin: learnt from " << learner.skin_pixels() << " skin pixels, wrote "
              << out << "\n";
  } catch (const std::exception& e) {
    std::cerr << "hmc-learn-skin: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
