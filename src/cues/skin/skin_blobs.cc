#include "cues/skin/skin_blobs.h"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace hmc::cues {
namespace {

constexpr int kMaxMergeComponents = 256;
constexpr int kMaxMergePasses = 4;
// Forward and backward passes that hand cut skin pixels back to a blob.
constexpr int kGiveBackRounds = 2;

int box_gap(const cv::Rect& a, const cv::Rect& b) {
  const int gx = std::max({0, b.x - (a.x + a.width), a.x - (b.x + b.width)});
  const int gy = std::max({0, b.y - (a.y + a.height), a.y - (b.y + b.height)});
  return std::max(gx, gy);
}

}  // namespace

void SkinBlobDetector::cut_at_chroma_edges(const cv::Mat& bgr, cv::Mat& mask) {
  cut_.create(bgr.size(), CV_8UC1);
  cut_.setTo(0);
  const auto chroma = [](const cv::Vec3b& c) {
    const float s = static_cast<float>(c[0]) + c[1] + c[2];
    return s > 0.0f ? cv::Vec2f(c[2] / s, c[1] / s) : cv::Vec2f(0.0f, 0.0f);
  };
  // A skin pixel is cut when its two neighbours along a row or a column differ, so a
  // transition spread over a blended pixel still shows; at a sharp edge the pixels on both
  // sides of it are cut, a line two pixels wide that 8-connectivity cannot cross.
  const float limit = static_cast<float>(config_.chroma_cut);
  const auto differs = [&](const cv::Vec3b& a, const cv::Vec3b& b) {
    const cv::Vec2f ca = chroma(a), cb = chroma(b);
    return std::max(std::abs(ca[0] - cb[0]), std::abs(ca[1] - cb[1])) > limit;
  };
  for (int y = 1; y + 1 < bgr.rows; ++y) {
    const cv::Vec3b* up = bgr.ptr<cv::Vec3b>(y - 1);
    const cv::Vec3b* row = bgr.ptr<cv::Vec3b>(y);
    const cv::Vec3b* down = bgr.ptr<cv::Vec3b>(y + 1);
    const uint8_t* m = mask.ptr<uint8_t>(y);
    uint8_t* cut_row = cut_.ptr<uint8_t>(y);
    for (int x = 1; x + 1 < bgr.cols; ++x) {
      if (m[x] != 0 && (differs(row[x - 1], row[x + 1]) || differs(up[x], down[x]))) {
        cut_row[x] = 255;
      }
    }
  }
  mask.copyTo(uncut_);
  mask.setTo(0, cut_);
}

void SkinBlobDetector::give_back_cut_pixels(cv::Mat& mask) {
  // Each cut skin pixel joins the blob of a labelled 4-neighbour: from the left or above in a
  // forward pass, from the right or below in a backward one, repeated so that wider cuts (a
  // textured patch inside a face) fill from their rims. The cut only decides which pixels are
  // connected, not which are skin.
  const int rows = labels_.rows, cols = labels_.cols;
  // Only the box around the uncut pixels can change: outside it no pixel is skin and no label
  // is set, so the passes run over the box alone, with the same outcome.
  const cv::Rect box = cv::boundingRect(uncut_);
  for (int round = 0; round < kGiveBackRounds; ++round) {
    for (int y = box.y; y < box.y + box.height; ++y) {
      const uint8_t* whole = uncut_.ptr<uint8_t>(y);
      int* l = labels_.ptr<int>(y);
      const int* l_up = y > 0 ? labels_.ptr<int>(y - 1) : nullptr;
      for (int x = box.x; x < box.x + box.width; ++x) {
        if (whole[x] == 0 || l[x] > 0) continue;
        if (x > 0 && l[x - 1] > 0) {
          l[x] = l[x - 1];
        } else if (l_up != nullptr && l_up[x] > 0) {
          l[x] = l_up[x];
        }
      }
    }
    for (int y = box.y + box.height - 1; y >= box.y; --y) {
      const uint8_t* whole = uncut_.ptr<uint8_t>(y);
      int* l = labels_.ptr<int>(y);
      const int* l_down = y + 1 < rows ? labels_.ptr<int>(y + 1) : nullptr;
      for (int x = box.x + box.width - 1; x >= box.x; --x) {
        if (whole[x] == 0 || l[x] > 0) continue;
        if (x + 1 < cols && l[x + 1] > 0) {
          l[x] = l[x + 1];
        } else if (l_down != nullptr && l_down[x] > 0) {
          l[x] = l_down[x];
        }
      }
    }
  }
  uncut_.copyTo(mask);
}

SkinBlobDetector::SkinBlobDetector(const SkinBlobConfig& config) : config_(config) {
  if (config_.open_px > 0) {
    const int k = 2 * config_.open_px + 1;
    kernel_ = cv::getStructuringElement(cv::MORPH_ELLIPSE, cv::Size(k, k));
  }
  accum_.reserve(1024);
}

void SkinBlobDetector::process(const cv::Mat& probability, const cv::Mat& bgr, cv::Mat& mask,
                               SkinBlobs& out) {
  if (probability.empty() || probability.type() != CV_8UC1 || bgr.size() != probability.size() ||
      bgr.type() != CV_8UC3) {
    throw std::invalid_argument(
        "SkinBlobDetector: expected an 8-bit probability image and a BGR8 image of one size");
  }
  out.count = 0;
  cv::threshold(probability, mask, config_.threshold * 255.0, 255, cv::THRESH_BINARY);
  if (!kernel_.empty()) cv::morphologyEx(mask, mask, cv::MORPH_OPEN, kernel_);
  const bool cut = config_.chroma_cut > 0.0;
  if (cut) cut_at_chroma_edges(bgr, mask);
  const int n = cv::connectedComponents(mask, labels_, 8, CV_32S);
  if (cut) give_back_cut_pixels(mask);
  accum_.assign(static_cast<std::size_t>(std::max(n, 1)), Accum{});
  for (auto& a : accum_) {
    a.x0 = a.y0 = 1 << 30;
    a.x1 = a.y1 = -1;
  }
  for (int y = 0; y < labels_.rows; ++y) {
    const int* l = labels_.ptr<int>(y);
    const cv::Vec3b* c = bgr.ptr<cv::Vec3b>(y);
    for (int x = 0; x < labels_.cols; ++x) {
      if (l[x] <= 0) continue;
      Accum& a = accum_[l[x]];
      const double s = static_cast<double>(c[x][0]) + c[x][1] + c[x][2];
      a.n += 1.0;
      a.sx += x;
      a.sy += y;
      a.sxx += static_cast<double>(x) * x;
      a.syy += static_cast<double>(y) * y;
      a.sxy += static_cast<double>(x) * y;
      if (s > 0) {
        a.sr += c[x][2] / s;
        a.sg += c[x][1] / s;
      }
      a.x0 = std::min(a.x0, x);
      a.y0 = std::min(a.y0, y);
      a.x1 = std::max(a.x1, x);
      a.y1 = std::max(a.y1, y);
    }
  }
  // Merge small blobs into the nearest-by-gap neighbour until none moves. The pairwise search
  // is quadratic, so a frame full of skin-coloured clutter (wood, brick) skips merging and
  // keeps only blobs that are large on their own; passes are bounded for the same reason.
  bool merged = n - 1 <= kMaxMergeComponents;
  for (int pass = 0; merged && pass < kMaxMergePasses; ++pass) {
    merged = false;
    for (int i = 1; i < n; ++i) {
      Accum& a = accum_[i];
      if (a.n <= 0 || a.n >= config_.merge_max_area_px) continue;
      const cv::Rect ra(a.x0, a.y0, a.x1 - a.x0 + 1, a.y1 - a.y0 + 1);
      int best = -1;
      int best_gap = config_.merge_gap_px + 1;
      for (int j = 1; j < n; ++j) {
        if (j == i || accum_[j].n <= 0) continue;
        const Accum& b = accum_[j];
        const int gap = box_gap(ra, cv::Rect(b.x0, b.y0, b.x1 - b.x0 + 1, b.y1 - b.y0 + 1));
        if (gap < best_gap) {
          best_gap = gap;
          best = j;
        }
      }
      if (best < 0) continue;
      Accum& b = accum_[best];
      b.n += a.n;
      b.sx += a.sx;
      b.sy += a.sy;
      b.sxx += a.sxx;
      b.syy += a.syy;
      b.sxy += a.sxy;
      b.sr += a.sr;
      b.sg += a.sg;
      b.x0 = std::min(a.x0, b.x0);
      b.y0 = std::min(a.y0, b.y0);
      b.x1 = std::max(a.x1, b.x1);
      b.y1 = std::max(a.y1, b.y1);
      a.n = 0;
      merged = true;
    }
  }
  for (int i = 1; i < n; ++i) {
    const Accum& a = accum_[i];
    if (a.n < config_.min_area_px) continue;
    SkinBlob blob;
    blob.area = static_cast<float>(a.n);
    blob.centroid = {static_cast<float>(a.sx / a.n), static_cast<float>(a.sy / a.n)};
    blob.chroma = {static_cast<float>(a.sr / a.n), static_cast<float>(a.sg / a.n)};
    blob.box = cv::Rect(a.x0, a.y0, a.x1 - a.x0 + 1, a.y1 - a.y0 + 1);
    {
      // Central second moments, px^2; their larger eigenvector is the blob's long axis.
      const double mx = a.sx / a.n, my = a.sy / a.n;
      const double cxx = std::max(0.0, a.sxx / a.n - mx * mx);
      const double cyy = std::max(0.0, a.syy / a.n - my * my);
      const double cxy = a.sxy / a.n - mx * my;
      const double mean = 0.5 * (cxx + cyy);
      const double root = std::sqrt(0.25 * (cxx - cyy) * (cxx - cyy) + cxy * cxy);
      const double angle = 0.5 * std::atan2(2.0 * cxy, cxx - cyy);
      blob.axis = {static_cast<float>(std::cos(angle)), static_cast<float>(std::sin(angle))};
      blob.half_length_px = static_cast<float>(std::sqrt(3.0 * (mean + root)));
      blob.half_width_px = static_cast<float>(std::sqrt(3.0 * std::max(0.0, mean - root)));
    }
    // Keep the kMaxBlobs largest: insertion into the sorted fixed array.
    int pos = out.count;
    if (pos == SkinBlobs::kMaxBlobs) {
      if (out.blobs[pos - 1].area >= blob.area) continue;
      --pos;
    } else {
      ++out.count;
    }
    while (pos > 0 && out.blobs[pos - 1].area < blob.area) {
      out.blobs[pos] = out.blobs[pos - 1];
      --pos;
    }
    out.blobs[pos] = blob;
  }
}

}  // namespace hmc::cues
