#include <fcntl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "turnstyle/bridge/link.h"

namespace turnstyle::bridge {

namespace {
constexpr std::size_t kMaxPacketBytes = 128 * 1024;  // more than a frame
}  // namespace

LoopbackLink::LoopbackLink(FaultPlan plan) : plan_(plan), rng_(plan.seed) {}

void LoopbackLink::step() {
  ++now_;
  if (down_steps_ > 0) --down_steps_;
}

Status LoopbackLink::transmit(bool from_device, std::span<const std::uint8_t> packet) {
  if (down_steps_ > 0) return Status(ErrorCode::kDeviceError, "loopback link is disconnected");
  ++sent_;
  std::deque<Pending>& queue = from_device ? to_host_ : to_device_;
  if (rng_.uniform() < plan_.disconnect) {
    ++counts_.disconnects;
    down_steps_ = plan_.disconnect_steps;
    to_host_.clear();
    to_device_.clear();
    return Status(ErrorCode::kDeviceError, "loopback link disconnected");
  }
  if (rng_.uniform() < plan_.drop) {
    ++counts_.dropped;
    return Status();  // the sender cannot tell
  }
  Pending p{Packet(packet.begin(), packet.end()), now_};
  if (!p.packet.empty() && rng_.uniform() < plan_.bit_flip) {
    ++counts_.bit_flipped;
    const std::uint64_t bit = rng_.below(p.packet.size() * 8);
    p.packet[bit / 8] = static_cast<std::uint8_t>(p.packet[bit / 8] ^ (1u << (bit % 8)));
  }
  if (p.packet.size() > 1 && rng_.uniform() < plan_.truncate) {
    ++counts_.truncated;
    p.packet.resize(static_cast<std::size_t>(rng_.below(p.packet.size())));
  }
  if (rng_.uniform() < plan_.stall) {
    ++counts_.stalled;
    p.due = now_ + static_cast<std::uint64_t>(plan_.stall_steps);
  }
  const bool duplicate = rng_.uniform() < plan_.duplicate;
  if (rng_.uniform() < plan_.reorder && !queue.empty()) {
    ++counts_.reordered;
    queue.insert(queue.end() - 1, p);  // ahead of the packet sent before it
  } else {
    queue.push_back(p);
  }
  if (duplicate) {
    ++counts_.duplicated;
    queue.push_back(queue.back());
  }
  return Status();
}

Result<std::optional<Packet>> LoopbackLink::deliver(bool to_device) {
  if (down_steps_ > 0) return Status(ErrorCode::kDeviceError, "loopback link is disconnected");
  std::deque<Pending>& queue = to_device ? to_device_ : to_host_;
  const auto due = std::find_if(queue.begin(), queue.end(), [&](const Pending& p) { return p.due <= now_; });
  if (due == queue.end()) return std::optional<Packet>();
  Packet packet = std::move(due->packet);
  queue.erase(due);
  return std::optional<Packet>(std::move(packet));
}

SocketLink::~SocketLink() {
  if (fd_ >= 0) ::close(fd_);
}

Result<std::pair<SocketLink, SocketLink>> SocketLink::pair() {
  int fds[2];
  if (::socketpair(AF_UNIX, SOCK_SEQPACKET | SOCK_NONBLOCK | SOCK_CLOEXEC, 0, fds) != 0) {
    return Status(ErrorCode::kIoError, std::string("socketpair: ") + std::strerror(errno));
  }
  return std::pair<SocketLink, SocketLink>(SocketLink(fds[0]), SocketLink(fds[1]));
}

Result<SocketLink> SocketLink::adopt(int fd) {
  int type = 0;
  socklen_t length = sizeof type;
  if (fd < 0 || ::getsockopt(fd, SOL_SOCKET, SO_TYPE, &type, &length) != 0 || type != SOCK_SEQPACKET) {
    return Status(ErrorCode::kInvalidArgument, "file descriptor " + std::to_string(fd) + " is not a SOCK_SEQPACKET socket");
  }
  ::fcntl(fd, F_SETFD, FD_CLOEXEC);
  return SocketLink(fd);
}

Status SocketLink::send(std::span<const std::uint8_t> packet) {
  if (fd_ < 0) return Status(ErrorCode::kDeviceError, "socket link is closed");
  while (true) {
    const ssize_t n = ::send(fd_, packet.data(), packet.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n >= 0) return Status();
    if (errno == EINTR) continue;
    if (errno == EAGAIN || errno == EWOULDBLOCK) return Status(ErrorCode::kTimeout, "socket link is full");
    return Status(ErrorCode::kDeviceError, std::string("socket link: ") + std::strerror(errno));
  }
}

Result<std::optional<Packet>> SocketLink::receive() {
  if (fd_ < 0) return Status(ErrorCode::kDeviceError, "socket link is closed");
  Packet p(kMaxPacketBytes);
  while (true) {
    const ssize_t n = ::recv(fd_, p.data(), p.size(), MSG_DONTWAIT);
    if (n > 0) {
      p.resize(static_cast<std::size_t>(n));
      return std::optional<Packet>(std::move(p));
    }
    if (n == 0) {
      peer_closed_ = true;
      return Status(ErrorCode::kDeviceError, "socket link: the peer closed it");
    }
    if (errno == EINTR) continue;
    if (errno == EAGAIN || errno == EWOULDBLOCK) return std::optional<Packet>();
    return Status(ErrorCode::kDeviceError, std::string("socket link: ") + std::strerror(errno));
  }
}

}  // namespace turnstyle::bridge
