#include <algorithm>

#include "turnstyle/bridge/link.h"

namespace turnstyle::bridge {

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

}  // namespace turnstyle::bridge
