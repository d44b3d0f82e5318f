#include "sim/world/bvh.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "core/files.h"

namespace hmc::sim {
namespace {

struct Token {
  std::string text;
  int line = 0;
};

/// Largest |OFFSET| component accepted, file units.
constexpr double kMaxOffset = 10000.0;

[[noreturn]] void fail(const std::string& source, int line, const std::string& what) {
  throw std::runtime_error(source + ":" + std::to_string(line) + ": " + what);
}

bool is_position(BvhChannel c) {
  return c == BvhChannel::kXpos || c == BvhChannel::kYpos || c == BvhChannel::kZpos;
}

const char* channel_name(BvhChannel c) {
  switch (c) {
    case BvhChannel::kXpos:
      return "Xposition";
    case BvhChannel::kYpos:
      return "Yposition";
    case BvhChannel::kZpos:
      return "Zposition";
    case BvhChannel::kXrot:
      return "Xrotation";
    case BvhChannel::kYrot:
      return "Yrotation";
    case BvhChannel::kZrot:
      return "Zrotation";
  }
  return "?";
}

bool parse_channel(const std::string& s, BvhChannel& out) {
  static const std::pair<const char*, BvhChannel> kNames[] = {
      {"Xposition", BvhChannel::kXpos}, {"Yposition", BvhChannel::kYpos},
      {"Zposition", BvhChannel::kZpos}, {"Xrotation", BvhChannel::kXrot},
      {"Yrotation", BvhChannel::kYrot}, {"Zrotation", BvhChannel::kZrot}};
  for (const auto& [name, c] : kNames) {
    if (s.size() == std::char_traits<char>::length(name)) {
      bool eq = true;
      for (std::size_t i = 0; i < s.size(); ++i) {
        if (std::tolower(static_cast<unsigned char>(s[i])) !=
            std::tolower(static_cast<unsigned char>(name[i]))) {
          eq = false;
          break;
        }
      }
      if (eq) {
        out = c;
        return true;
      }
    }
  }
  return false;
}

class HierarchyParser {
 public:
  HierarchyParser(std::vector<Token> tokens, std::string source)
      : tokens_(std::move(tokens)), source_(std::move(source)) {}

  std::vector<BvhJoint> parse() {
    expect("HIERARCHY");
    while (pos_ < tokens_.size()) {
      const Token& t = peek();
      if (t.text == "ROOT") {
        ++pos_;
        joint(-1);
      } else {
        fail(source_, t.line, "expected ROOT or MOTION, got '" + t.text + "'");
      }
    }
    if (joints_.empty()) fail(source_, 1, "no ROOT joint in the HIERARCHY section");
    return std::move(joints_);
  }

 private:
  const Token& peek() const {
    if (pos_ >= tokens_.size()) {
      fail(source_, tokens_.empty() ? 1 : tokens_.back().line, "unexpected end of HIERARCHY");
    }
    return tokens_[pos_];
  }
  const Token& next() {
    const Token& t = peek();
    ++pos_;
    return t;
  }
  void expect(const std::string& word) {
    const Token& t = next();
    if (t.text != word) fail(source_, t.line, "expected '" + word + "', got '" + t.text + "'");
  }
  double number() {
    const Token& t = next();
    char* end = nullptr;
    const double v = std::strtod(t.text.c_str(), &end);
    if (end == t.text.c_str() || *end != '\0' || !std::isfinite(v)) {
      fail(source_, t.line, "expected a number, got '" + t.text + "'");
    }
    return v;
  }
  Eigen::Vector3d offset() {
    const int line = peek().line;
    expect("OFFSET");
    const double x = number();
    const double y = number();
    const double z = number();
    // Bones are centimetres to metres long in any unit a BVH uses (cm, inches, m); 1e30 would
    // put the person out of every view and all truth at one point without another error.
    for (const double v : {x, y, z}) {
      if (std::abs(v) > kMaxOffset) {
        fail(source_, line,
             "OFFSET component " + std::to_string(v) + " is beyond ±" +
                 std::to_string(static_cast<int>(kMaxOffset)) +
                 " file units; no bone is that long");
      }
    }
    return {x, y, z};
  }
  std::string name() {
    const Token& first = next();
    std::string n = first.text;
    while (pos_ < tokens_.size() && tokens_[pos_].line == first.line && tokens_[pos_].text != "{") {
      n += " " + tokens_[pos_++].text;
    }
    return n;
  }

  void joint(int parent) {
    BvhJoint j;
    j.parent = parent;
    j.name = name();
    expect("{");
    j.offset = offset();
    const int index = static_cast<int>(joints_.size());
    if (peek().text == "CHANNELS") {
      const int line = next().line;
      const double n = number();
      if (n < 0 || n > 6 || n != std::floor(n)) {
        fail(source_, line, "CHANNELS count must be 0 to 6, got " + std::to_string(n));
      }
      for (int k = 0; k < static_cast<int>(n); ++k) {
        const Token& t = next();
        BvhChannel c;
        if (!parse_channel(t.text, c)) {
          fail(source_, t.line,
               "unknown channel '" + t.text + "' (use Xposition..Zposition, Xrotation..Zrotation)");
        }
        j.channels.push_back(c);
      }
    }
    j.channel_begin = channel_count_;
    channel_count_ += static_cast<int>(j.channels.size());
    joints_.push_back(j);
    while (true) {
      const Token& t = next();
      if (t.text == "}") break;
      if (t.text == "JOINT") {
        joint(index);
      } else if (t.text == "End") {
        expect("Site");
        expect("{");
        const Eigen::Vector3d e = offset();
        expect("}");
        joints_[index].has_end_site = true;
        joints_[index].end_site = e;
      } else {
        fail(source_, t.line,
             "expected JOINT, End Site or '}' in joint '" + joints_[index].name + "', got '" +
                 t.text + "'");
      }
    }
  }

  std::vector<Token> tokens_;
  std::string source_;
  std::size_t pos_ = 0;
  std::vector<BvhJoint> joints_;
  int channel_count_ = 0;
};

}  // namespace

std::vector<BvhChannel> parse_channels(const std::string& names) {
  std::istringstream in(names);
  std::string s;
  std::vector<BvhChannel> out;
  while (in >> s) {
    BvhChannel c;
    if (!parse_channel(s, c)) throw std::runtime_error("unknown BVH channel '" + s + "'");
    out.push_back(c);
  }
  return out;
}

Bvh::Bvh(std::vector<BvhJoint> joints, double frame_time_s, std::vector<std::vector<double>> frames,
         std::string source)
    : joints_(std::move(joints)),
      frame_time_(frame_time_s),
      frames_(std::move(frames)),
      source_(std::move(source)) {
  channel_count_ = 0;
  for (std::size_t j = 0; j < joints_.size(); ++j) {
    // Forward kinematics composes joints in storage order, so parents must come first.
    if (joints_[j].parent < -1 || joints_[j].parent >= static_cast<int>(j)) {
      throw std::runtime_error(source_ + ": joint '" + joints_[j].name +
                               "' must come after its parent (index " +
                               std::to_string(joints_[j].parent) + ")");
    }
    joints_[j].channel_begin = channel_count_;
    channel_count_ += static_cast<int>(joints_[j].channels.size());
  }
  if (!(frame_time_ > 0)) throw std::runtime_error(source_ + ": frame time must be positive");
  for (std::size_t i = 0; i < frames_.size(); ++i) {
    if (static_cast<int>(frames_[i].size()) != channel_count_) {
      throw std::runtime_error(source_ + ": frame " + std::to_string(i) + " has " +
                               std::to_string(frames_[i].size()) + " values, expected " +
                               std::to_string(channel_count_));
    }
  }
  // A joint whose position channels hover around its OFFSET stores absolute translations
  // (Bandai Namco writes them on every joint); otherwise they are added to the OFFSET (CMU
  // root). Decided once per joint from the mean over the frames.
  absolute_.assign(joints_.size(), false);
  for (std::size_t j = 0; j < joints_.size(); ++j) {
    const BvhJoint& jt = joints_[j];
    if (jt.offset.norm() < 1e-9 || frames_.empty()) continue;
    // Compared on the axes that have a channel; the others keep the OFFSET either way.
    Eigen::Vector3d mean = jt.offset * static_cast<double>(frames_.size());
    bool any = false;
    for (std::size_t k = 0; k < jt.channels.size(); ++k) {
      const BvhChannel c = jt.channels[k];
      if (!is_position(c)) continue;
      any = true;
      double sum = 0.0;
      for (const auto& f : frames_) sum += f[jt.channel_begin + k];
      mean[static_cast<int>(c)] = sum;
    }
    if (!any) continue;
    mean /= static_cast<double>(frames_.size());
    absolute_[j] = (mean - jt.offset).norm() < 0.25 * jt.offset.norm();
  }
}

int Bvh::find(const std::string& name) const {
  for (int i = 0; i < joint_count(); ++i) {
    if (joints_[i].name == name) return i;
  }
  return -1;
}

void Bvh::local_transforms(int i, double unit_scale, std::vector<Eigen::Isometry3d>& out) const {
  const std::vector<double>& f = frames_.at(i);
  out.resize(joints_.size());
  for (std::size_t j = 0; j < joints_.size(); ++j) {
    const BvhJoint& jt = joints_[j];
    Eigen::Vector3d t = jt.offset;
    // r = r * R_axis(angle) per rotation channel, as column operations on plain doubles: this
    // runs for every joint of every frame, and Eigen's expression templates are slow unoptimised.
    double r[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};  // r[row][col]
    for (std::size_t k = 0; k < jt.channels.size(); ++k) {
      const BvhChannel ch = jt.channels[k];
      const double v = f[jt.channel_begin + k];
      if (is_position(ch)) {
        const int axis = static_cast<int>(ch);
        t[axis] = absolute_[j] ? v : jt.offset[axis] + v;
        continue;
      }
      // Post-multiplying by a rotation about axis `a` mixes the other two columns p, q:
      // col_p' = c col_p + s col_q, col_q' = -s col_p + c col_q (x: p=y q=z, y: p=z q=x,
      // z: p=x q=y).
      const double rad = v * M_PI / 180.0;
      const double c = std::cos(rad);
      const double sn = std::sin(rad);
      const int p = ch == BvhChannel::kXrot ? 1 : ch == BvhChannel::kYrot ? 2 : 0;
      const int q = ch == BvhChannel::kXrot ? 2 : ch == BvhChannel::kYrot ? 0 : 1;
      for (int row = 0; row < 3; ++row) {
        const double a = r[row][p];
        const double b = r[row][q];
        r[row][p] = c * a + sn * b;
        r[row][q] = -sn * a + c * b;
      }
    }
    Eigen::Matrix4d& m = out[j].matrix();
    for (int row = 0; row < 3; ++row) {
      for (int col = 0; col < 3; ++col) m(row, col) = r[row][col];
      m(row, 3) = t[row] * unit_scale;
      m(3, row) = 0.0;
    }
    m(3, 3) = 1.0;
  }
}

void Bvh::forward_kinematics(int i, double unit_scale, std::vector<Eigen::Isometry3d>& out) const {
  local_transforms(i, unit_scale, out);
  for (std::size_t j = 0; j < joints_.size(); ++j) {
    if (joints_[j].parent >= 0) out[j] = out[joints_[j].parent] * out[j];
  }
}

std::string Bvh::to_text() const {
  std::ostringstream o;
  o.precision(9);
  o << "HIERARCHY\n";
  // Joints are stored in depth-first order, so children follow their parent.
  std::vector<int> open;
  auto indent = [&](std::size_t d) { return std::string(2 * d, ' '); };
  auto close_to = [&](int parent) {
    while (!open.empty() && open.back() != parent) {
      const int j = open.back();
      open.pop_back();
      if (joints_[j].has_end_site) {
        const auto& e = joints_[j].end_site;
        o << indent(open.size() + 1) << "End Site\n"
          << indent(open.size() + 1) << "{\n"
          << indent(open.size() + 2) << "OFFSET " << e.x() << " " << e.y() << " " << e.z() << "\n"
          << indent(open.size() + 1) << "}\n";
      }
      o << indent(open.size()) << "}\n";
    }
  };
  for (int j = 0; j < joint_count(); ++j) {
    const BvhJoint& jt = joints_[j];
    close_to(jt.parent);
    o << indent(open.size()) << (jt.parent < 0 ? "ROOT " : "JOINT ") << jt.name << "\n"
      << indent(open.size()) << "{\n"
      << indent(open.size() + 1) << "OFFSET " << jt.offset.x() << " " << jt.offset.y() << " "
      << jt.offset.z() << "\n";
    if (!jt.channels.empty()) {
      o << indent(open.size() + 1) << "CHANNELS " << jt.channels.size();
      for (BvhChannel c : jt.channels) o << " " << channel_name(c);
      o << "\n";
    }
    open.push_back(j);
  }
  close_to(-1);
  o << "MOTION\nFrames: " << frames_.size() << "\nFrame Time: " << frame_time_ << "\n";
  for (const auto& f : frames_) {
    for (std::size_t k = 0; k < f.size(); ++k) o << (k ? " " : "") << f[k];
    o << "\n";
  }
  return o.str();
}

Bvh parse_bvh(const std::string& text, const std::string& source) {
  // The MOTION keyword on a line of its own (a joint name may contain the word).
  std::size_t motion = std::string::npos;
  for (std::size_t at = text.find("MOTION"); at != std::string::npos;
       at = text.find("MOTION", at + 1)) {
    const std::size_t line_start = text.find_last_not_of(" \t", at == 0 ? 0 : at - 1);
    const bool starts_line = at == 0 || line_start == std::string::npos ||
                             text[line_start] == '\n' || text[line_start] == '\r';
    const bool ends_word =
        at + 6 == text.size() || std::isspace(static_cast<unsigned char>(text[at + 6]));
    if (starts_line && ends_word) {
      motion = at;
      break;
    }
  }
  if (motion == std::string::npos) fail(source, 1, "no MOTION section; is this a BVH file?");
  std::vector<Token> tokens;
  int line = 1;
  {
    std::size_t i = 0;
    while (i < motion) {
      const char c = text[i];
      if (c == '\n') {
        ++line;
        ++i;
      } else if (std::isspace(static_cast<unsigned char>(c))) {
        ++i;
      } else if (c == '{' || c == '}') {
        tokens.push_back({std::string(1, c), line});
        ++i;
      } else {
        const std::size_t b = i;
        while (i < motion && !std::isspace(static_cast<unsigned char>(text[i])) && text[i] != '{' &&
               text[i] != '}') {
          ++i;
        }
        tokens.push_back({text.substr(b, i - b), line});
      }
    }
  }
  // Where the root declares its channels: a row that disagrees with the HIERARCHY is most
  // often a root with 3 channels where the rows hold 6, so the message points there.
  int root_channels_line = 0;
  for (const Token& t : tokens) {
    if (t.text == "CHANNELS") {
      root_channels_line = t.line;
      break;
    }
  }
  std::vector<BvhJoint> joints = HierarchyParser(std::move(tokens), source).parse();
  int channels = 0;
  for (const auto& j : joints) channels += static_cast<int>(j.channels.size());
  const auto declared = [&] {
    return "the HIERARCHY declares " + std::to_string(channels) + " channels (ROOT '" +
           joints.front().name + "' " + std::to_string(joints.front().channels.size()) +
           (root_channels_line > 0 ? " at line " + std::to_string(root_channels_line) : "") +
           "); check the CHANNELS lines";
  };

  // MOTION / Frames: N / Frame Time: t / rows.
  const char* p = text.c_str() + motion + 6;
  const char* const end = text.c_str() + text.size();
  // Skips white space; true if it crossed the end of a line.
  auto skip_space = [&]() {
    bool new_line = false;
    while (p < end && std::isspace(static_cast<unsigned char>(*p))) {
      if (*p == '\n') {
        ++line;
        new_line = true;
      }
      ++p;
    }
    return new_line;
  };
  auto expect_word = [&](const char* w) {
    skip_space();
    const std::size_t n = std::char_traits<char>::length(w);
    if (static_cast<std::size_t>(end - p) < n || std::string(p, n) != w) {
      fail(source, line, std::string("expected '") + w + "'");
    }
    p += n;
  };
  auto read_number = [&](const char* what) {
    skip_space();
    char* e = nullptr;
    const double v = std::strtod(p, &e);
    if (e == p || !std::isfinite(v)) fail(source, line, std::string("expected ") + what);
    p = e;
    return v;
  };
  expect_word("Frames:");
  const double n_frames = read_number("the frame count after 'Frames:'");
  if (n_frames < 0 || n_frames != std::floor(n_frames)) fail(source, line, "bad frame count");
  expect_word("Frame");
  expect_word("Time:");
  const double frame_time = read_number("the frame time in seconds after 'Frame Time:'");
  if (!(frame_time > 0)) fail(source, line, "Frame Time must be positive");
  // Every value takes at least two bytes ("0 "): a count the rest of the file cannot hold is
  // an error before memory for it is taken (Frames: 100000000 in a small file took 2.4 GB).
  const double values_left = static_cast<double>(end - p) / 2 + 1;
  if (n_frames * std::max(channels, 1) > values_left) {
    // As a double: Frames: 1e31 does not fit a long (UBSan, found by fuzz/fuzz_bvh.cc).
    std::ostringstream count;
    count << std::fixed << std::setprecision(0) << n_frames;
    fail(source, line,
         "declares " + count.str() + " frames of " + std::to_string(channels) +
             " channels, more than the rest of the file can hold");
  }
  std::vector<std::vector<double>> frames(static_cast<std::size_t>(n_frames));
  for (auto& f : frames) {
    f.resize(channels);
    int row_line = line;
    for (int k = 0; k < channels; ++k) {
      const bool new_line = skip_space();
      if (k == 0) row_line = line;
      if (p >= end) {
        fail(source, line,
             "file ends inside the motion data: declared " +
                 std::to_string(static_cast<long>(n_frames)) + " frames of " +
                 std::to_string(channels) + " channels");
      }
      // One frame a line: a row that ends early is the row's fault, not the file end's.
      if (k > 0 && new_line) {
        fail(source, row_line, "the frame has " + std::to_string(k) + " values but " + declared());
      }
      f[k] = read_number("a channel value");
    }
    while (p < end && (*p == ' ' || *p == '\t' || *p == '\r')) ++p;
    if (p < end && *p != '\n') {
      fail(source, row_line,
           "the frame has more than " + std::to_string(channels) + " values but " + declared());
    }
  }
  skip_space();
  if (p < end) fail(source, line, "more motion data than the declared frame count");
  return Bvh(std::move(joints), frame_time, std::move(frames), source);
}

Bvh load_bvh(const std::filesystem::path& file) {
  return parse_bvh(read_file(file, "BVH file",
                             "motions live in $HMC_DATA_DIR/motions, default "
                             "../shared/data/motions"),
                   file.string());
}

}  // namespace hmc::sim
