// Framing and parsing of PTU-D46 replies, and the timestamped position history.
#include "drivers/ptu/ptu_protocol.h"

#include <gtest/gtest.h>

#include "drivers/ptu/position_history.h"

namespace hmc::drivers {
namespace {

using ptu_protocol::first_number;
using ptu_protocol::parse_line;
using Kind = ptu_protocol::Reply::Kind;

TEST(PtuProtocol, ParsesAcksValuesAndErrors) {
  EXPECT_EQ(parse_line("*").kind, Kind::kAck);
  const auto v = parse_line("* 185.1428");
  EXPECT_EQ(v.kind, Kind::kValue);
  EXPECT_EQ(v.text, "185.1428");
  const auto e = parse_line("! Maximum allowable Pan position is 3090");
  EXPECT_EQ(e.kind, Kind::kError);
  EXPECT_EQ(e.text, "Maximum allowable Pan position is 3090");
}

TEST(PtuProtocol, EchoAndNoiseBeforeTheReplyArePrefix) {
  const auto r = parse_line("PP * Current Pan position is -12");
  EXPECT_EQ(r.kind, Kind::kValue);
  EXPECT_EQ(r.prefix, "PP");
  EXPECT_EQ(first_number(r.text), -12.0);
  const auto g = parse_line("#$%zz* 5");
  EXPECT_EQ(g.kind, Kind::kValue);
  EXPECT_EQ(g.garbage_bytes, 5u);
}

TEST(PtuProtocol, LimitTokensAreCountedAndRemoved) {
  const auto r = parse_line("!T!T!P!P*");
  EXPECT_EQ(r.kind, Kind::kAck);
  EXPECT_EQ(r.pan_limit_hits, 2);
  EXPECT_EQ(r.tilt_limit_hits, 2);
  const auto p = parse_line("!P* 3150");
  EXPECT_EQ(p.kind, Kind::kValue);
  EXPECT_EQ(p.pan_limit_hits, 1);
}

TEST(PtuProtocol, BannerIsNoise) {
  const auto r = parse_line("PTU-D46 Pan-Tilt Controller v2.14.1, (C)1988-2010 FLIR Systems");
  EXPECT_EQ(r.kind, Kind::kNoise);
  EXPECT_GT(r.garbage_bytes, 0u);
}

TEST(PtuProtocol, FirstNumberTakesWholeWordsOnly) {
  EXPECT_EQ(first_number("185.1428 seconds arc per Pan position"), 185.1428);
  EXPECT_EQ(first_number("Minimum Pan position is -3090"), -3090.0);
  EXPECT_EQ(first_number("v2.14.1 D46"), std::nullopt);
  EXPECT_EQ(first_number(""), std::nullopt);
}

TEST(AxisHistory, InterpolatesAndHoldsAtTheEnds) {
  AxisHistory h(4);
  EXPECT_EQ(h.at(0), std::nullopt);
  EXPECT_TRUE(h.push(100, 1.0));
  EXPECT_TRUE(h.push(200, 3.0));
  EXPECT_DOUBLE_EQ(*h.at(150), 2.0);
  EXPECT_DOUBLE_EQ(*h.at(50), 1.0);
  EXPECT_DOUBLE_EQ(*h.at(250), 3.0);
  EXPECT_FALSE(h.push(150, 9.0));  // older than the newest: refused
  EXPECT_DOUBLE_EQ(*h.at(175), 2.5);
}

TEST(AxisHistory, RingKeepsTheNewest) {
  AxisHistory h(3);
  for (int i = 0; i < 10; ++i) h.push(i * 10, i);
  EXPECT_EQ(h.size(), 3u);
  EXPECT_EQ(h.oldest_t_ns(), 70);
  EXPECT_EQ(h.newest_t_ns(), 90);
  EXPECT_DOUBLE_EQ(*h.at(0), 7.0);
  EXPECT_DOUBLE_EQ(*h.at(85), 8.5);
}

TEST(PositionHistory, EachAxisOnItsOwnTimeline) {
  PositionHistory h(8);
  h.push_pan(100, 0.0);
  EXPECT_EQ(h.at(100), std::nullopt);  // tilt not measured yet
  h.push_tilt(110, 1.0);
  h.push_pan(200, 1.0);
  h.push_tilt(210, 2.0);
  const auto s = h.at(160);
  ASSERT_TRUE(s.has_value());
  EXPECT_EQ(s->t_ns, 160);
  EXPECT_DOUBLE_EQ(s->pan_rad, 0.6);
  EXPECT_DOUBLE_EQ(s->tilt_rad, 1.5);
}

}  // namespace
}  // namespace hmc::drivers
