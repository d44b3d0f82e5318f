#include "pipeline/eval/pose_reader.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <sstream>
#include <stdexcept>
#include <string>

#include "core/config.h"
#include "core/files.h"

namespace hmc::pipeline {

namespace {

using nlohmann::json;

/// A number, or NaN for the null that stands for a non-finite one.
bool to_number(const json& j, double& out) {
  if (j.is_null()) {
    out = std::numeric_limits<double>::quiet_NaN();
    return true;
  }
  if (!j.is_number()) return false;
  out = j.get<double>();
  return true;
}

/// Parses one non-blank line; throws std::invalid_argument with the message after "FILE:LINE: ".
PoseLine parse_line(const std::string& text, const PoseFields& required) {
  const json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded() || !j.is_object()) {
    throw std::invalid_argument(
        "not a JSON object (a truncated line, or not a poses.jsonl written by hmc-track)");
  }
  const auto field = [&](const char* key, bool needed) -> const json* {
    const auto it = j.find(key);
    if (it != j.end()) return &*it;
    if (needed) throw std::invalid_argument(fmt::format("no \"{}\"", key));
    return nullptr;
  };
  PoseLine p;
  const json* seq = field("seq", true);
  if (!seq->is_number_unsigned()) throw std::invalid_argument("\"seq\" is not a number >= 0");
  p.seq = seq->get<uint64_t>();
  if (const json* t = field("t_device_ns", required.t_device_ns)) {
    if (!t->is_number_integer()) throw std::invalid_argument("\"t_device_ns\" is not an integer");
    p.t_device_ns = t->get<int64_t>();
  }
  if (const json* s = field("status", required.status)) {
    if (!s->is_string()) throw std::invalid_argument("\"status\" is not a string");
    try {
      p.status = config::parse_enum(s->get<std::string>(), pf::kTrackStatusNames, "\"status\"");
    } catch (const config::ConfigError& e) {
      throw std::invalid_argument(e.what());
    }
  }
  if (const json* x = field("state", required.state)) {
    if (!x->is_array() || x->size() != model::kStateDim) {
      throw std::invalid_argument(
          fmt::format("\"state\" is not an array of {} numbers", model::kStateDim));
    }
    for (int i = 0; i < model::kStateDim; ++i) {
      if (!to_number((*x)[static_cast<std::size_t>(i)], p.state[i])) {
        throw std::invalid_argument(fmt::format("\"state\"[{}] is not a number", i));
      }
    }
  }
  if (const json* joints = field("joints", required.joints)) {
    if (!joints->is_object()) throw std::invalid_argument("\"joints\" is not an object");
    for (std::size_t k = 0; k < model::kJointCount; ++k) {
      const std::string name(model::kJointNames[k]);
      const auto it = joints->find(name);
      if (it == joints->end()) throw std::invalid_argument(fmt::format("no \"joints\".{}", name));
      bool ok = it->is_array() && it->size() == 3;
      for (std::size_t a = 0; ok && a < 3; ++a) ok = to_number((*it)[a], p.joints[k][a]);
      if (!ok) {
        throw std::invalid_argument(fmt::format("\"joints\".{} is not [x, y, z] in metres", name));
      }
    }
  }
  return p;
}

}  // namespace

std::vector<PoseLine> read_poses(const std::filesystem::path& file, const PoseFields& required) {
  std::istringstream in(
      read_file(file, "poses.jsonl", "hmc-track --out DIR writes DIR/poses.jsonl"));
  std::vector<PoseLine> out;
  std::string text;
  for (int line = 1; std::getline(in, text); ++line) {
    if (text.empty()) continue;
    try {
      out.push_back(parse_line(text, required));
    } catch (const std::invalid_argument& e) {
      throw std::runtime_error(fmt::format("{}:{}: {}", file.string(), line, e.what()));
    }
    out.back().line = line;
  }
  return out;
}

}  // namespace hmc::pipeline
