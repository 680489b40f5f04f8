// Transports behind one interface: a Link carries whole USB-transfer-sized packets between
// the scanner and the host. LoopbackLink is the in-process pair, with fault injection, that
// tests and the demo use in place of the USB device.
#pragma once
#include <cstdint>
#include <deque>
#include <optional>
#include <utility>
#include <span>
#include <vector>

#include "turnstyle/base/random.h"
#include "turnstyle/base/status.h"

namespace turnstyle::bridge {

using Packet = std::vector<std::uint8_t>;

/// One end of a packet link. Non-blocking; kDeviceError while the link is down.
class Link {
 public:
  virtual ~Link() = default;
  virtual Status send(std::span<const std::uint8_t> packet) = 0;
  /// The next packet received, or nullopt when none is waiting.
  virtual Result<std::optional<Packet>> receive() = 0;
};

/// Fault probabilities per packet sent, and the lengths of stalls and disconnections in steps.
struct FaultPlan {
  double drop = 0, duplicate = 0, reorder = 0, bit_flip = 0, truncate = 0, stall = 0, disconnect = 0;
  int stall_steps = 5, disconnect_steps = 20;
  std::uint64_t seed = 1;
};

struct FaultCounts {
  std::uint64_t dropped = 0, duplicated = 0, reordered = 0, bit_flipped = 0, truncated = 0, stalled = 0, disconnects = 0;
  std::uint64_t total() const { return dropped + duplicated + reordered + bit_flipped + truncated + stalled + disconnects; }
};

/// Two connected ends (device = scanner side, host = turnstyle side) in one process. Faults
/// are applied to packets as they are sent, in both directions; step() advances time by one
/// tick (stalled packets come due, a disconnection ends). A disconnection drops everything
/// in flight and fails both ends' calls until it ends.
class LoopbackLink {
 public:
  explicit LoopbackLink(FaultPlan plan = {});
  Link& device() { return device_; }
  Link& host() { return host_; }
  void step();
  bool connected() const { return down_steps_ == 0; }
  const FaultCounts& faults() const { return counts_; }
  std::uint64_t packets_sent() const { return sent_; }

 private:
  struct Pending {
    Packet packet;
    std::uint64_t due = 0;
  };
  class End final : public Link {
   public:
    End(LoopbackLink& link, bool device) : link_(link), device_(device) {}
    Status send(std::span<const std::uint8_t> packet) override { return link_.transmit(device_, packet); }
    Result<std::optional<Packet>> receive() override { return link_.deliver(device_); }

   private:
    LoopbackLink& link_;
    bool device_;
  };
  Status transmit(bool from_device, std::span<const std::uint8_t> packet);
  Result<std::optional<Packet>> deliver(bool to_device);

  FaultPlan plan_;
  Rng rng_;
  FaultCounts counts_;
  End device_{*this, true}, host_{*this, false};
  std::deque<Pending> to_host_, to_device_;
  std::uint64_t now_ = 0, sent_ = 0;
  int down_steps_ = 0;
};

/// A Link over a SOCK_SEQPACKET socket (packet boundaries kept), e.g. one end of a
/// socketpair between two processes: what the crash-recovery tests run the host in, and what
/// `serve --link-fd` takes from a supervisor.
class SocketLink final : public Link {
 public:
  explicit SocketLink(int fd) : fd_(fd) {}
  SocketLink(SocketLink&& o) noexcept : fd_(o.fd_), peer_closed_(o.peer_closed_) { o.fd_ = -1; }
  /// Takes over an inherited descriptor after checking that it is a connected SOCK_SEQPACKET
  /// socket (kInvalidArgument otherwise); it is made close-on-exec.
  static Result<SocketLink> adopt(int fd);
  SocketLink& operator=(SocketLink&&) = delete;
  SocketLink(const SocketLink&) = delete;
  ~SocketLink() override;
  /// Two connected, non-blocking ends.
  static Result<std::pair<SocketLink, SocketLink>> pair();
  Status send(std::span<const std::uint8_t> packet) override;
  Result<std::optional<Packet>> receive() override;
  int release() { const int fd = fd_; fd_ = -1; return fd; }
  /// The other end closed the socket (a receive saw its end).
  bool peer_closed() const { return peer_closed_; }

 private:
  int fd_ = -1;
  bool peer_closed_ = false;
};

}  // namespace turnstyle::bridge
