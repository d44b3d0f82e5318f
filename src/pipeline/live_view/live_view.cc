#include "pipeline/live_view/live_view.h"

#include <arpa/inet.h>
#include <fmt/format.h>
#include <httplib.h>
#include <netinet/in.h>
#include <signal.h>
#include <spdlog/spdlog.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <charconv>
#include <cstring>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>
#include <vector>

namespace hmc::pipeline {

namespace {

constexpr std::string_view kBoundary = "hmcframe";
constexpr int kJpegQuality = 80;
// A stream with nothing new wakes this often to notice a closed client or a shutdown.
constexpr std::chrono::milliseconds kStreamWake{500};
// /frame.jpg waits this long for a fresh frame before answering with the last one.
constexpr std::chrono::milliseconds kSnapshotWait{1000};

constexpr const char* kPage = R"html(<!doctype html>
<html lang="en"><head><meta charset="utf-8"><title>hmc live view</title>
<style>
body{font-family:sans-serif;margin:12px;background:#222;color:#eee}
#overlay{display:block;min-width:320px;min-height:240px;background:#000;image-rendering:pixelated}
table{border-collapse:collapse;margin-top:8px}td{padding:1px 10px 1px 0}
#status.tracking{color:#4f4}#status.searching,#status.lost{color:#fc4}
.wrap{display:flex;gap:16px;align-items:flex-start}
</style></head><body>
<h3>hmc live view</h3>
<div class="wrap">
<img id="overlay" src="/stream.mjpg" alt="live overlay, MJPEG stream /stream.mjpg">
<div>
<table id="summary">
<tr><td>status</td><td id="status">(waiting for /status.json)</td></tr>
<tr><td>frame</td><td id="seq"></td></tr>
<tr><td>fps</td><td id="fps"></td></tr>
<tr><td>latency p50 / p95 / p99</td><td id="latency"></td></tr>
<tr><td>frames in / processed</td><td id="frames"></td></tr>
<tr><td>dropped / failed</td><td id="dropped"></td></tr>
<tr><td>ESS</td><td id="ess"></td></tr>
<tr><td>view frames sent / dropped</td><td id="view"></td></tr>
</table>
<table id="spread"><tr><td colspan="2">spread per joint [cm]</td></tr></table>
</div></div>
<script>
// ?mode=jpeg: refresh one JPEG at a time instead of the MJPEG stream.
const img = document.getElementById('overlay');
if (new URLSearchParams(location.search).get('mode') === 'jpeg') {
  const next = () => { img.src = '/frame.jpg?t=' + Date.now(); };
  img.onload = () => setTimeout(next, 100);
  img.onerror = () => setTimeout(next, 1000);
  next();
}
const set = (id, text) => { document.getElementById(id).textContent = text; };
const num = (v, d) => (v === null || v === undefined) ? '-' : v.toFixed(d);
async function refresh() {
  try {
    const r = await fetch('/status.json', {cache: 'no-store'});
    const s = await r.json();
    set('status', s.status);
    document.getElementById('status').className = s.status;
    set('seq', s.seq);
    set('fps', num(s.fps, 1));
    set('latency', num(s.latency_ms.p50, 1) + ' / ' + num(s.latency_ms.p95, 1) + ' / ' +
        num(s.latency_ms.p99, 1) + ' ms');
    set('frames', s.frames_in + ' / ' + s.frames_processed);
    set('dropped', s.frames_dropped + ' / ' + s.frames_failed);
    set('ess', num(s.ess, 0));
    set('view', s.view.frames_sent + ' / ' + s.view.frames_dropped);
    const t = document.getElementById('spread');
    for (const [joint, m] of Object.entries(s.spread_m)) {
      let row = document.getElementById('spread_' + joint);
      if (!row) {
        row = t.insertRow();
        row.id = 'spread_' + joint;
        row.insertCell().textContent = joint;
        row.insertCell();
      }
      row.cells[1].textContent = m === null ? '-' : (100 * m).toFixed(1);
    }
  } catch (e) {
    set('status', '(no connection to hmc-track)');
  }
  setTimeout(refresh, 500);
}
refresh();
</script></body></html>
)html";

bool parse_port(std::string_view text, int& port) {
  if (text.empty()) return false;
  const char* end = text.data() + text.size();
  const auto [p, ec] = std::from_chars(text.data(), end, port);
  return ec == std::errc() && p == end && port >= 0 && port <= 65535;
}

/// The bound socket's errno for `address`, for an actionable message when httplib's bind
/// fails (it reports only false).
std::string bind_error(const LiveViewAddress& address) {
  const bool v6 = address.host.find(':') != std::string::npos;
  const int fd = ::socket(v6 ? AF_INET6 : AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return std::strerror(errno);
  const int yes = 1;
  ::setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
  int rc = 0;
  if (v6) {
    sockaddr_in6 a{};
    a.sin6_family = AF_INET6;
    a.sin6_port = htons(static_cast<uint16_t>(address.port));
    ::inet_pton(AF_INET6, address.host.c_str(), &a.sin6_addr);
    rc = ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a));
  } else {
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<uint16_t>(address.port));
    ::inet_pton(AF_INET, address.host.c_str(), &a.sin_addr);
    rc = ::bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof(a));
  }
  const int err = errno;
  ::close(fd);
  if (rc == 0) return "the address could not be bound";
  if (err == EADDRINUSE) return "address already in use (another server listens on that port)";
  return std::strerror(err);
}

}  // namespace

LiveViewAddress LiveViewAddress::parse(std::string_view text) {
  const auto bad = [&](std::string_view why) {
    return std::invalid_argument(fmt::format(
        "--http '{}': {} (expected PORT, :PORT, localhost:PORT or an IP address with a port, "
        "e.g. 127.0.0.1:8080)",
        text, why));
  };
  LiveViewAddress a;
  std::string_view host;
  std::string_view port;
  if (!text.empty() && text.front() == '[') {
    const std::size_t close = text.find(']');
    if (close == std::string_view::npos || close + 1 >= text.size() || text[close + 1] != ':') {
      throw bad("an IPv6 address is written [ADDRESS]:PORT");
    }
    host = text.substr(1, close - 1);
    port = text.substr(close + 2);
  } else if (const std::size_t colon = text.rfind(':'); colon != std::string_view::npos) {
    host = text.substr(0, colon);
    port = text.substr(colon + 1);
    if (host.find(':') != std::string_view::npos) {
      throw bad("an IPv6 address is written [ADDRESS]:PORT");
    }
  } else {
    port = text;
  }
  if (!parse_port(port, a.port)) throw bad("the port must be a number from 0 to 65535");
  if (host.empty() || host == "localhost") host = "127.0.0.1";
  a.host = std::string(host);
  in_addr v4{};
  in6_addr v6{};
  if (::inet_pton(AF_INET, a.host.c_str(), &v4) == 1) {
    a.loopback = (ntohl(v4.s_addr) >> 24) == 127;
  } else if (::inet_pton(AF_INET6, a.host.c_str(), &v6) == 1) {
    a.loopback = IN6_IS_ADDR_LOOPBACK(&v6);
  } else {
    throw bad("the host must be a numeric IP address or localhost");
  }
  return a;
}

std::string LiveViewAddress::to_string() const {
  return host.find(':') != std::string::npos ? fmt::format("[{}]:{}", host, port)
                                             : fmt::format("{}:{}", host, port);
}

struct LiveView::Server {
  httplib::Server http;
  // Set from the listening thread once httplib runs, so that stop() is never lost.
  bool running = false;
};

LiveView::LiveView(const LiveViewAddress& address)
    : address_(address), server_(std::make_unique<Server>()) {
  // httplib sends without MSG_NOSIGNAL: a client closing mid-frame would raise SIGPIPE.
  struct sigaction old {};
  if (::sigaction(SIGPIPE, nullptr, &old) == 0 && old.sa_handler == SIG_DFL) {
    ::signal(SIGPIPE, SIG_IGN);
  }
  httplib::Server& http = server_->http;
  // SO_REUSEADDR only: httplib's default adds SO_REUSEPORT, which would let a second process
  // share the port silently instead of failing with "address in use".
  http.set_socket_options([](socket_t sock) {
    const int yes = 1;
    ::setsockopt(sock, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof(yes));
  });
  http.new_task_queue = [this] {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      server_->running = true;
    }
    changed_.notify_all();
    return new httplib::ThreadPool(8);
  };
  http.set_keep_alive_timeout(2);
  http.set_read_timeout(2, 0);
  http.set_write_timeout(2, 0);
  http.set_pre_routing_handler([](const httplib::Request& req, httplib::Response& res) {
    if (req.method == "GET") return httplib::Server::HandlerResponse::Unhandled;
    res.status = 405;
    res.set_header("Allow", "GET");
    res.set_content("hmc live view: read-only, GET only\n", "text/plain");
    return httplib::Server::HandlerResponse::Handled;
  });
  http.Get("/", [](const httplib::Request&, httplib::Response& res) {
    res.set_header("Cache-Control", "no-store");
    res.set_content(kPage, "text/html; charset=utf-8");
  });
  http.Get("/status.json", [this](const httplib::Request&, httplib::Response& res) {
    res.set_header("Cache-Control", "no-store");
    res.set_content(status_json(), "application/json");
  });
  http.Get("/frame.jpg", [this](const httplib::Request&, httplib::Response& res) {
    uint64_t current = 0;
    {
      std::lock_guard<std::mutex> lock(mutex_);
      current = slot_.image_version;
    }
    cv::Mat image;
    add_viewer(1);
    uint64_t got = take_frame(current, image, kSnapshotWait);
    add_viewer(-1);
    if (got == 0 && current > 0) got = take_frame(current - 1, image, kSnapshotWait);
    std::vector<uchar> jpeg;
    if (got == 0 || !cv::imencode(".jpg", image, jpeg, {cv::IMWRITE_JPEG_QUALITY, kJpegQuality})) {
      res.status = 503;
      res.set_content("hmc live view: no frame yet\n", "text/plain");
      return;
    }
    count_sent();
    res.set_header("Cache-Control", "no-store");
    res.set_content(reinterpret_cast<const char*>(jpeg.data()), jpeg.size(), "image/jpeg");
  });
  http.Get("/stream.mjpg", [this](const httplib::Request&, httplib::Response& res) {
    struct Stream {
      uint64_t version = 0;
      cv::Mat image;
      std::vector<uchar> jpeg;
      std::string header;
    };
    add_viewer(1);
    res.set_header("Cache-Control", "no-store");
    res.set_content_provider(
        fmt::format("multipart/x-mixed-replace; boundary={}", kBoundary),
        [this, stream = std::make_shared<Stream>()](std::size_t, httplib::DataSink& sink) {
          const uint64_t got = take_frame(stream->version, stream->image, kStreamWake);
          if (got == 0) {
            std::lock_guard<std::mutex> lock(mutex_);
            return !stopping_ && sink.is_writable();
          }
          stream->version = got;
          if (!cv::imencode(".jpg", stream->image, stream->jpeg,
                            {cv::IMWRITE_JPEG_QUALITY, kJpegQuality})) {
            return false;
          }
          stream->header =
              fmt::format("--{}\r\nContent-Type: image/jpeg\r\nContent-Length: {}\r\n\r\n",
                          kBoundary, stream->jpeg.size());
          if (!sink.write(stream->header.data(), stream->header.size()) ||
              !sink.write(reinterpret_cast<const char*>(stream->jpeg.data()),
                          stream->jpeg.size())) {
            return false;
          }
          // The part is whole once its Content-Length bytes are out: a client that has what it
          // wanted may hang up before the delimiter's CRLF.
          count_sent();
          return sink.write("\r\n", 2);
        },
        [this](bool) { add_viewer(-1); });
  });

  const bool bound = address_.port == 0 ? (port_ = http.bind_to_any_port(address_.host)) > 0
                                        : http.bind_to_port(address_.host, port_ = address_.port);
  if (!bound) {
    throw std::runtime_error(
        fmt::format("--http {}: cannot listen: {}", address_.to_string(), bind_error(address_)));
  }
  thread_ = std::thread([this] { server_->http.listen_after_bind(); });
  std::unique_lock<std::mutex> lock(mutex_);
  changed_.wait(lock, [this] { return server_->running; });
  if (!address_.loopback) {
    spdlog::warn(
        "--http {}: serving on a non-loopback address; anyone who can reach it sees "
        "the camera",
        address_.to_string());
  }
  spdlog::info("live view on {}", url());
}

LiveView::~LiveView() {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    stopping_ = true;
  }
  changed_.notify_all();
  server_->http.stop();
  if (thread_.joinable()) thread_.join();
}

std::string LiveView::url() const {
  LiveViewAddress a = address_;
  a.port = port_;
  return "http://" + a.to_string() + "/";
}

void LiveView::push(const LiveStatus& status, const cv::Mat* overlay_bgr) {
  if (overlay_bgr != nullptr) frames_pushed_.fetch_add(1, std::memory_order_relaxed);
  std::unique_lock<std::mutex> lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock()) {
    // A server thread is copying out: drop rather than wait for it.
    if (overlay_bgr != nullptr) frames_dropped_.fetch_add(1, std::memory_order_relaxed);
    return;
  }
  slot_.status = status;
  if (overlay_bgr != nullptr && !overlay_bgr->empty()) {
    if (slot_.image_version > 0 && !slot_.image_taken) {
      frames_dropped_.fetch_add(1, std::memory_order_relaxed);
    }
    overlay_bgr->copyTo(slot_.image);
    ++slot_.image_version;
    slot_.image_taken = false;
  }
  lock.unlock();
  changed_.notify_all();
}

uint64_t LiveView::take_frame(uint64_t version, cv::Mat& out, std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  if (!changed_.wait_for(lock, timeout,
                         [&] { return stopping_ || slot_.image_version > version; }) ||
      stopping_) {
    return 0;
  }
  slot_.image.copyTo(out);
  slot_.image_taken = true;
  return slot_.image_version;
}

LiveStatus LiveView::status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return slot_.status;
}

void LiveView::add_viewer(int delta) {
  {
    std::lock_guard<std::mutex> lock(mutex_);
    viewers_.fetch_add(delta, std::memory_order_relaxed);
  }
  changed_.notify_all();
}

void LiveView::count_sent() {
  {
    // Not mutex_: a push must not find the slot held by a count and drop its frame.
    std::lock_guard<std::mutex> lock(sent_mutex_);
    frames_sent_.fetch_add(1, std::memory_order_relaxed);
  }
  sent_changed_.notify_all();
}

bool LiveView::wait_for_viewers(int n, std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(mutex_);
  return changed_.wait_for(lock, timeout, [&] { return viewers_.load() >= n; });
}

bool LiveView::wait_for_frames_sent(uint64_t n, std::chrono::milliseconds timeout) {
  std::unique_lock<std::mutex> lock(sent_mutex_);
  return sent_changed_.wait_for(lock, timeout, [&] { return frames_sent_.load() >= n; });
}

LiveViewStats LiveView::stats() const {
  LiveViewStats s;
  s.frames_pushed = frames_pushed_.load(std::memory_order_relaxed);
  s.frames_dropped = frames_dropped_.load(std::memory_order_relaxed);
  s.frames_sent = frames_sent_.load(std::memory_order_relaxed);
  s.viewers = viewers_.load(std::memory_order_relaxed);
  return s;
}

std::string LiveView::status_json() const {
  const LiveStatus s = status();
  const LiveViewStats v = stats();
  // Ordered, so that the page lists the joints in the model's order.
  nlohmann::ordered_json spread = nlohmann::ordered_json::object();
  for (int j = 0; j < model::kJointCount; ++j) {
    spread[std::string(model::kJointNames[j])] = s.spread_m[j];
  }
  const nlohmann::ordered_json j = {
      {"seq", s.seq},
      {"status", std::string(pf::track_status_name(s.status))},
      {"fps", s.fps},
      {"latency_ms",
       {{"p50", s.latency_p50_ms}, {"p95", s.latency_p95_ms}, {"p99", s.latency_p99_ms}}},
      {"frames_in", s.frames_in},
      {"frames_processed", s.frames_processed},
      {"frames_dropped", s.frames_dropped},
      {"frames_failed", s.frames_failed},
      {"ess", s.ess},
      {"spread_m", spread},
      {"view",
       {{"frames_pushed", v.frames_pushed},
        {"frames_dropped", v.frames_dropped},
        {"frames_sent", v.frames_sent},
        {"viewers", v.viewers}}}};
  return j.dump();
}

}  // namespace hmc::pipeline
