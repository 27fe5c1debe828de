#pragma once

// What one client asked for (`subscribe`): chains, joints, fields and a rate. Parsed once per
// request into fixed masks; applying it per frame is bit tests only.

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "server/stream_types.hpp"

namespace legik::server {

//! Per-joint fields a client can select (bit flags).
enum class JointField : std::uint8_t {
  Pos = 1,
  Measured = 2,
  ErrM = 4,
  QuatXyzw = 8,  //!< segment orientation; only when a client lists it
};
//! The fields of a client that did not choose: all but quat_xyzw (for avatar clients, opt-in).
inline constexpr std::uint8_t kAllJointFields = 1 | 2 | 4;

struct Subscription {
  [[nodiscard]] static constexpr std::array<std::uint32_t, kMaxChains> all_joints() noexcept {
    std::array<std::uint32_t, kMaxChains> m{};
    m.fill(0xFFFFFFFFu);
    return m;
  }

  std::uint32_t chain_mask = 0xFFFFFFFFu;   //!< bit c: chain c of StreamInfo::chains is sent
  std::array<std::uint32_t, kMaxChains> joint_mask = all_joints();  //!< bit j of [c]: joint j of chain c
  std::uint8_t fields = kAllJointFields;    //!< JointField bits
  std::uint32_t divisor = 1;                //!< send frames whose seq % divisor == 0
  double rate_hz = 0.0;                     //!< effective rate: source rate / divisor
  bool stats = false;                       //!< also send `stats` once a second

  [[nodiscard]] bool has(JointField f) const noexcept {
    return (fields & static_cast<std::uint8_t>(f)) != 0;
  }
  [[nodiscard]] bool wants_chain(std::size_t c) const noexcept {
    return c < 32 && ((chain_mask >> c) & 1u) != 0;
  }
  [[nodiscard]] bool wants_joint(std::size_t c, std::size_t j) const noexcept {
    return c < kMaxChains && j < 32 && ((joint_mask[c] >> j) & 1u) != 0;
  }
  //! True when frame `seq` passes the decimation.
  [[nodiscard]] bool wants_seq(std::uint64_t seq) const noexcept { return seq % divisor == 0; }
  //! True when the same frame text serves both (same chains, joints, fields; stats excluded).
  [[nodiscard]] bool same_content(const Subscription& o) const noexcept {
    return chain_mask == o.chain_mask && joint_mask == o.joint_mask && fields == o.fields;
  }
  friend bool operator==(const Subscription&, const Subscription&) = default;
};

//! The subscription of a client that sent nothing: every frame, every field, at the source rate.
[[nodiscard]] Subscription default_subscription(const StreamInfo& info) noexcept;

//! The integer divisor that brings `source_hz` closest to `rate_hz` without exceeding it
//! (at least 1). Both must be > 0.
[[nodiscard]] std::uint32_t rate_divisor(double source_hz, double rate_hz) noexcept;

//! Parses a `subscribe` request (already parsed as JSON text) against the stream. On success
//! returns the subscription; on a bad request returns nullopt and sets `error` to a message that
//! names the offending key or value.
[[nodiscard]] std::optional<Subscription> parse_subscribe(std::string_view json_text,
                                                          const StreamInfo& info,
                                                          std::string& error);

}  // namespace legik::server
