#pragma once

// What bench_latency's clients and bench_loopback's receiver share: CLOCK_REALTIME in
// nanoseconds (the clock of legikd's t.*_ns stamps), and one recvmsg that also returns the
// kernel's receive timestamp of the data (the socket needs SO_TIMESTAMPNS on).

#include <sys/socket.h>
#include <sys/types.h>

#include <array>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <ctime>

namespace legik::bench {

[[nodiscard]] inline std::int64_t realtime_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_REALTIME, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

struct TimestampedRead {
  ssize_t bytes = 0;           //!< recvmsg's result (errno holds the error when < 0)
  std::int64_t kernel_ns = 0;  //!< the kernel's receive timestamp; 0 when the read carried none
  std::int64_t read_ns = 0;    //!< CLOCK_REALTIME right after recvmsg returned
};

[[nodiscard]] inline TimestampedRead recv_timestamped(int fd, char* data, std::size_t size,
                                                      int flags) noexcept {
  iovec iov{data, size};
  alignas(cmsghdr) std::array<char, CMSG_SPACE(sizeof(timespec)) * 2> control{};
  msghdr msg{};
  msg.msg_iov = &iov;
  msg.msg_iovlen = 1;
  msg.msg_control = control.data();
  msg.msg_controllen = control.size();
  TimestampedRead r;
  r.bytes = ::recvmsg(fd, &msg, flags);
  r.read_ns = realtime_ns();
  if (r.bytes <= 0) return r;
  for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
    if (c->cmsg_level == SOL_SOCKET && c->cmsg_type == SCM_TIMESTAMPNS) {
      timespec ts{};
      std::memcpy(&ts, CMSG_DATA(c), sizeof ts);
      r.kernel_ns = static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
    }
  }
  return r;
}

}  // namespace legik::bench
